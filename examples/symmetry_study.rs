//! The symmetry study of docs/validation.md: every object of `gpsym::mesh::families` through
//! mesh → analyze → GP → validate, with the wrong minima of A(M)GPD on the ES6D-style GP, on
//! the paper-style GP, and of the certified default (the paper GP when it passes, else GSD).
//!
//! `cargo run --release --example symmetry_study -- [SAMPLES] [OUT.json] [FAMILY,…]`
//! (default 30000 samples; the per-object rows go to OUT.json when given).

use anyhow::{Context, Result};
use gpsym::mesh::families::study_objects;
use gpsym::validate::{SampleSet, StudyRow, ValidationOptions, study_row};
use std::collections::BTreeMap;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let samples: usize = match args.first() {
        Some(s) => s.parse().context("SAMPLES must be a number")?,
        None => 30_000,
    };
    let out = args.get(1).filter(|s| !s.is_empty());
    let only: Option<Vec<&str>> = args.get(2).map(|s| s.split(',').collect());
    let t = std::time::Instant::now();
    let set = SampleSet::new(samples, 12);
    let opts = ValidationOptions::default();
    // STUDY_SKIP=FILE skips the objects named in FILE (one name a line: a resumed run).
    let skip: Vec<String> = match std::env::var("STUDY_SKIP") {
        Ok(f) => std::fs::read_to_string(&f)
            .with_context(|| format!("reading {f}"))?
            .lines()
            .map(str::to_string)
            .collect(),
        Err(_) => Vec::new(),
    };
    let mut by_family: BTreeMap<&str, Vec<_>> = BTreeMap::new();
    for o in study_objects()
        .into_iter()
        .filter(|o| only.as_ref().is_none_or(|f| f.contains(&o.family)))
        .filter(|o| !skip.contains(&o.name))
    {
        by_family.entry(o.family).or_default().push(o);
    }
    // Round-robin over the families, so that any prefix of the run covers all of them.
    let mut objects = Vec::new();
    let mut queues: Vec<std::vec::IntoIter<_>> =
        by_family.into_values().map(|v| v.into_iter()).collect();
    loop {
        let before = objects.len();
        objects.extend(queues.iter_mut().filter_map(|q| q.next()));
        if objects.len() == before {
            break;
        }
    }
    eprintln!("{} objects, {samples} samples", objects.len());
    // STUDY_MESHES=DIR also writes every object as PLY (to validate one with `gpsym`).
    if let Ok(dir) = std::env::var("STUDY_MESHES") {
        for o in &objects {
            let path =
                std::path::Path::new(&dir).join(format!("{}.ply", o.name.replace('/', "__")));
            gpsym::util::write_atomic(&path, o.mesh.to_ply_ascii().as_bytes())?;
        }
    }
    // Workers take the objects in order (a work queue), so a run cut short has done a prefix.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<Result<StudyRow>>>> = objects
        .iter()
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    std::thread::scope(|scope| {
        for _ in 0..rayon::current_num_threads().max(1) {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(o) = objects.get(i) else { break };
                let r = study_row(o, &opts, &set).with_context(|| o.name.clone());
                if let Ok(r) = &r {
                    eprintln!(
                        "{:<45} cat {} (built {}) |G| {:>2}  es6d {:>3}  paper {:>3}  default {} {:>3}",
                        r.name,
                        r.category,
                        r.expected_category,
                        r.group_order,
                        r.es6d_wrong,
                        r.paper_wrong,
                        r.default_metric,
                        r.default_wrong
                    );
                }
                if let Ok(mut slot) = slots[i].lock() {
                    *slot = Some(r);
                }
            });
        }
    });
    let mut rows: Vec<StudyRow> = Vec::new();
    for slot in slots {
        match slot.into_inner() {
            Ok(Some(r)) => rows.push(r?),
            _ => anyhow::bail!("a study worker failed"),
        }
    }
    if let Some(p) = out {
        let text = serde_json::to_string_pretty(&rows)? + "\n";
        gpsym::util::write_atomic(std::path::Path::new(p), text.as_bytes())?;
    }
    print_table(&rows);
    println!(
        "{} objects in {:.1} s",
        rows.len(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Per family: objects, category as built, and for each construction the objects with wrong
/// minima and their total.
fn print_table(rows: &[StudyRow]) {
    let mut fam: BTreeMap<&str, Vec<&StudyRow>> = BTreeMap::new();
    for r in rows {
        fam.entry(r.family.as_str()).or_default().push(r);
    }
    println!(
        "| family | objects | category as built | ES6D GP: objects failing (wrong minima) | paper GP | default: objects failing (wrong minima) | default metric |"
    );
    println!("|---|---|---|---|---|---|---|");
    let cell = |rs: &[&StudyRow], f: &dyn Fn(&StudyRow) -> usize| {
        let bad = rs.iter().filter(|r| f(r) > 0).count();
        let total: usize = rs.iter().map(|r| f(r)).sum();
        format!("{bad} ({total})")
    };
    for (name, rs) in &fam {
        let matched = rs
            .iter()
            .filter(|r| r.category == r.expected_category)
            .count();
        let mut metrics: BTreeMap<&str, usize> = BTreeMap::new();
        for r in rs {
            *metrics.entry(r.default_metric.name()).or_default() += 1;
        }
        let metrics: Vec<String> = metrics.iter().map(|(m, n)| format!("{m} {n}")).collect();
        println!(
            "| {name} | {} | {matched}/{} | {} | {} | {} | {} |",
            rs.len(),
            rs.len(),
            cell(rs, &|r| r.es6d_wrong),
            cell(rs, &|r| r.paper_wrong),
            cell(rs, &|r| r.default_wrong),
            metrics.join(", ")
        );
    }
}
