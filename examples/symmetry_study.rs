//! The symmetry study of docs/validation.md: every object of `gpsym::mesh::families` through
//! mesh → analyze → GP → validate, with the wrong minima of A(M)GPD on the ES6D-style GP, on
//! the paper-style GP, and of the certified default (the paper GP when it passes, else GSD).
//!
//! `cargo run --release --example symmetry_study -- [SAMPLES] [OUT.json] [FAMILY,…]`
//! (default 30000 samples; the per-object rows go to OUT.json when given).

use anyhow::{Context, Result};
use gpsym::mesh::families::study_objects;
use gpsym::validate::{study_row, SampleSet, StudyRow, ValidationOptions};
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
    let objects: Vec<_> = study_objects()
        .into_iter()
        .filter(|o| only.as_ref().is_none_or(|f| f.contains(&o.family)))
        .collect();
    eprintln!("{} objects, {samples} samples", objects.len());
    let mut rows: Vec<StudyRow> = Vec::new();
    for o in &objects {
        let r = study_row(o, &opts, &set).with_context(|| o.name.clone())?;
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
        rows.push(r);
    }
    if let Some(p) = out {
        let text = serde_json::to_string_pretty(&rows)? + "\n";
        gpsym::util::write_atomic(std::path::Path::new(p), text.as_bytes())?;
    }
    print_table(&rows);
    println!("{} objects in {:.1} s", rows.len(), t.elapsed().as_secs_f64());
    Ok(())
}

/// Per family: objects, category as built, and for each construction the objects with wrong
/// minima and their total.
fn print_table(rows: &[StudyRow]) {
    let mut fam: BTreeMap<&str, Vec<&StudyRow>> = BTreeMap::new();
    for r in rows {
        fam.entry(r.family.as_str()).or_default().push(r);
    }
    println!("| family | objects | category as built | ES6D GP: objects failing (wrong minima) | paper GP | default: objects failing (wrong minima) | default metric |");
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
            *metrics.entry(r.default_metric.as_str()).or_default() += 1;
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
