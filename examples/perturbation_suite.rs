//! The perturbation suite (issue 9): the 30 T-LESS models changed the ways users' meshes differ
//! from BOP's CAD models (pose, tessellation, noise, point clouds, units, decimation), each
//! analysed with the default options and compared with BOP's `models_info.json` by groups
//! (`gpsym::bop::compare`, the reference moved with the pose). Prints the agreement per variant
//! and the objects that disagree.
//!
//! ```sh
//! cargo run --example perturbation_suite -- [--seed N] [--set tuning|heldout|all] [--models 1,5,27]
//! ```
//!
//! `--slip` prints, instead of the agreement, the slippage statistics per object (about BOP's
//! continuous axis for round objects, the least-slipping principal axis for the others) and
//! the noise estimates: the calibration data of the continuous-axis decision.
//!
//! `--variants TEXT` keeps the variants whose name contains TEXT (e.g. `cloud`).
//!
//! `--dump DIR` also writes every perturbed model, as analysed, to
//! `DIR/<variant>/obj_NNNNNN.ply` (ascii PLY; a cloud without faces), to look at one with
//! `gpsym analyze --explain`.
//!
//! `--set tuning` (default) is the list the thresholds were tuned on (seed 1); `heldout` holds
//! other levels (0.4 mm noise, 20k, 30k and 200k clouds, noise of 0.1–1 % of the diameter,
//! inches with noise, 10 % decimation), meant for other seeds. Data: `$GPSYM_SHARED` or `../shared` (as the tests).

use gpsym::bop::{ModelsInfo, compare, object_id};
use gpsym::mesh::perturb::{self, Perturbation};
use gpsym::mesh::{Mesh, find_meshes};
use gpsym::report::{ReportOptions, Unit, analyze_mesh};
use nalgebra::Isometry3;
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

type Make = Box<dyn Fn(&Mesh, u64) -> gpsym::Result<(Mesh, Isometry3<f64>)> + Sync>;

/// One variant: a name, how to make it from a model (in mm) and a seed, and the unit to analyse it in.
struct Variant {
    name: String,
    make: Make,
    unit: Option<Unit>,
}

fn plain(p: Perturbation) -> Variant {
    Variant {
        name: match p {
            Perturbation::VertexNoise(s) => format!("vertex noise {s} mm"),
            Perturbation::Cloud(n, s) if s > 0.0 => format!("cloud {n} + noise {s} mm"),
            _ => p.name(),
        },
        make: Box::new(move |m, seed| p.apply(m, seed)),
        unit: None,
    }
}

/// Vertex noise of `pct` % of the model's diameter.
fn noise_pct(pct: f64) -> Variant {
    Variant {
        name: format!("vertex noise {pct} % of d"),
        make: Box::new(move |m, seed| {
            let sigma = pct / 100.0 * m.diameter();
            Ok((
                perturb::with_vertex_noise(m, sigma, seed)?,
                Isometry3::identity(),
            ))
        }),
        unit: None,
    }
}

/// The model in another unit (`mm_per_unit` mm per mesh unit), after vertex noise `sigma_mm`.
fn in_unit(name: &str, unit: Unit, sigma_mm: f64) -> Variant {
    Variant {
        name: name.into(),
        make: Box::new(move |m, seed| {
            let noisy = if sigma_mm > 0.0 {
                perturb::with_vertex_noise(m, sigma_mm, seed)?
            } else {
                m.clone()
            };
            Ok((
                perturb::scaled(&noisy, 1.0 / unit.to_mm())?,
                Isometry3::identity(),
            ))
        }),
        unit: Some(unit),
    }
}

/// The variants of `set` whose name contains `filter` (`--variants`; all when `None`).
fn variants_matching(set: &str, filter: Option<&str>) -> Vec<Variant> {
    variants(set)
        .into_iter()
        .filter(|v| filter.is_none_or(|f| v.name.contains(f)))
        .collect()
}

fn variants(set: &str) -> Vec<Variant> {
    use Perturbation::*;
    let tuning = || {
        vec![
            plain(Pose),
            plain(SubdividedPosed),
            plain(VertexNoise(0.3)),
            plain(VertexNoise(0.5)),
            plain(Cloud(60_000, 0.0)),
            plain(Cloud(60_000, 0.5)),
            plain(Cloud(100_000, 0.0)),
            plain(Cloud(10_000, 0.0)),
            in_unit("in cm", Unit::Cm, 0.0),
            in_unit("in inches", Unit::In, 0.0),
            plain(DecimateShare(0.25)),
            plain(DecimateFaces(2000)),
        ]
    };
    let heldout = || {
        vec![
            plain(VertexNoise(0.4)),
            plain(Cloud(20_000, 0.0)),
            plain(Cloud(30_000, 0.0)),
            plain(Cloud(200_000, 0.0)),
            plain(Cloud(20_000, 0.3)),
            plain(Cloud(200_000, 0.3)),
            noise_pct(0.1),
            noise_pct(0.3),
            noise_pct(0.5),
            noise_pct(1.0),
            in_unit("in inches + noise 0.3 mm", Unit::In, 0.3),
            plain(DecimateShare(0.1)),
        ]
    };
    match set {
        "heldout" => heldout(),
        "all" => tuning().into_iter().chain(heldout()).collect(),
        _ => tuning(),
    }
}

/// Model `id` changed as variant `v` makes it (its per-object seed), the rigid motion it
/// underwent, and the analysis's symmetry test of it (centroid and diameter with it).
struct Perturbed {
    mesh: Mesh,
    pose: nalgebra::Isometry3<f64>,
    centroid: nalgebra::Point3<f64>,
    diameter: f64,
    test: gpsym::symmetry::SymmetryTest,
}

fn perturbed(v: &Variant, id: u32, m: &Mesh, seed: u64) -> gpsym::Result<Perturbed> {
    let (mesh, pose) = (v.make)(m, seed.wrapping_mul(1000) + id as u64)?;
    let (centroid, _) = mesh.centroid();
    let diameter = mesh.diameter();
    let test = gpsym::symmetry::SymmetryTest::new(&mesh, centroid, diameter, 100_000, 4000, 7);
    Ok(Perturbed {
        mesh,
        pose,
        centroid,
        diameter,
        test,
    })
}

/// The rows of one variant under its name.
fn print_rows(v: &Variant, rows: &[String]) {
    println!("== {}", v.name);
    for r in rows {
        println!("{r}");
    }
}

/// `--slip`: the slippage shares and noise estimates of every model of one variant.
fn slip_report(
    v: &Variant,
    models: &[(u32, Mesh)],
    reference: &ModelsInfo,
    seed: u64,
) -> gpsym::Result<()> {
    use nalgebra::{Unit, Vector3};
    let rows: Vec<String> = models
        .par_iter()
        .map(|(id, m)| {
            let Perturbed {
                mesh: p,
                pose,
                centroid: c,
                diameter: d,
                test: t,
            } = perturbed(v, *id, m, seed)?;
            let info = reference.objects.get(id).map(|i| i.transformed(&pose));
            let cont = info
                .as_ref()
                .and_then(|i| i.symmetries_continuous.as_ref())
                .and_then(|c| c.first().cloned());
            let angle = 5f64.to_radians();
            let (kind, s) = match cont {
                Some(bc) => {
                    let scale = v.unit.map_or(1.0, |u| u.to_mm());
                    let axis = Vector3::from(bc.axis).normalize();
                    let point = Vector3::from(bc.offset) / scale;
                    let mut off = (point - c.coords) / d;
                    off -= axis * axis.dot(&off);
                    ("round", t.slip_shares(&axis, &off, angle))
                }
                None => {
                    let pa = p.sample_surface(4000, 0x51).principal_axes(&c);
                    let best = pa
                        .axes
                        .iter()
                        .filter_map(|a: &Unit<Vector3<f64>>| {
                            t.slip_shares(a, &Vector3::zeros(), angle)
                        })
                        .min_by(|a, b| a.used.total_cmp(&b.used));
                    ("discrete", best)
                }
            };
            let f = |x: Option<f64>| x.map_or("  -  ".into(), |x| format!("{x:.3}"));
            Ok(format!(
                "obj {id:>2} {kind:<8} slip face {} pca {} used {} rough {:.1} | floor {:.4} p95 {:.4} noise {:.5} id-mean {:.4}",
                f(s.and_then(|s| s.face)),
                f(s.map(|s| s.pca)),
                f(s.map(|s| s.used)),
                t.face_roughness_deg,
                t.noise_floor,
                t.spacing_floor,
                t.surface_noise,
                t.identity_mean()
            ))
        })
        .collect::<gpsym::Result<_>>()?;
    print_rows(v, &rows);
    Ok(())
}

/// `--flips`: the distance statistics of BOP's first discrete symmetry of every model with one,
/// against the bounds of the discrete test (median, moderate band, within 4 % d, far share).
fn flip_report(
    v: &Variant,
    models: &[(u32, Mesh)],
    reference: &ModelsInfo,
    seed: u64,
) -> gpsym::Result<()> {
    use gpsym::symmetry::SymmetryCriteria;
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
    let rows: Vec<String> = models
        .par_iter()
        .filter_map(|(id, m)| {
            let info = reference.objects.get(id)?;
            info.symmetries_discrete.as_ref()?.first()?;
            Some((id, m, info))
        })
        .map(|(id, m, info)| {
            let Perturbed {
                pose,
                centroid: c,
                diameter: d,
                test: t,
                ..
            } = perturbed(v, *id, m, seed)?;
            let moved = info.transformed(&pose);
            let sd = moved.symmetries_discrete.unwrap_or_default();
            let mm = &sd[0];
            let r = Matrix3::new(
                mm[0], mm[1], mm[2], mm[4], mm[5], mm[6], mm[8], mm[9], mm[10],
            );
            let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
            // The symmetry x -> R x + t fixes the axis line; its point nearest the centroid.
            let scale = v.unit.map_or(1.0, |u| u.to_mm());
            let tr = Vector3::new(mm[3], mm[7], mm[11]) / scale;
            let axis = q.axis().map_or(Vector3::z(), |a| a.into_inner());
            // Solve (I - R) x = t in the least-squares sense for a point on the axis.
            let a = Matrix3::identity() - r;
            let x = a
                .pseudo_inverse(1e-9)
                .map_or(Vector3::zeros(), |pi| pi * tr);
            let mut off = (x - c.coords) / d;
            off -= axis * axis.dot(&off);
            let s = t.stats(&q, &off);
            // The tolerance floor as the analysis sets it, and the very checks of the discrete
            // test.
            let floor = gpsym::symmetry::analysis_floor(
                &t,
                &gpsym::symmetry::AnalysisOptions::default(),
                d,
            )?;
            let checks: Vec<String> = SymmetryCriteria::default()
                .checks(&s, t.noise_floor, floor)
                .iter()
                .map(|k| format!("{} {:.4}/{:.4}", k.criterion, k.value, k.bound))
                .collect();
            Ok(format!(
                "obj {id:>2} {} | floor {:.4} off {:.4}",
                checks.join(" "),
                floor,
                off.norm()
            ))
        })
        .collect::<gpsym::Result<_>>()?;
    print_rows(v, &rows);
    Ok(())
}

/// `--dump`: model `id` of variant `name` as an ascii PLY under `dir/<name as a file name>/`.
fn dump_mesh(dir: &std::path::Path, name: &str, id: u32, mesh: &Mesh) -> gpsym::Result<()> {
    let slug: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let sub = dir.join(slug);
    gpsym::util::ensure_parent_dir(&sub)?;
    let path = sub.join(format!("obj_{id:06}.ply"));
    gpsym::util::write_atomic(&path, mesh.to_ply_ascii().as_bytes())
}

fn shared_dir() -> PathBuf {
    let rel = std::env::var("GPSYM_SHARED").unwrap_or_else(|_| "../shared".into());
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn arg_after(args: &[String], flag: &str) -> Option<String> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seed: u64 = arg_after(&args, "--seed").map_or(Ok(1), |s| s.parse())?;
    let set = arg_after(&args, "--set").unwrap_or_else(|| "tuning".into());
    let only: Option<Vec<u32>> = arg_after(&args, "--models")
        .map(|s| s.split(',').map(|x| x.trim().parse()).collect())
        .transpose()?;
    let dir = shared_dir().join("data/tless/models");
    let reference = ModelsInfo::load(&dir.join("models_info.json"))?;
    let mut models: Vec<(u32, Mesh)> = find_meshes(&dir)?
        .par_iter()
        .filter_map(|f| Some((object_id(f)?, f.clone())))
        .filter(|(id, _)| only.as_ref().is_none_or(|o| o.contains(id)))
        .map(|(id, f)| Mesh::load(&f).map(|m| (id, m)))
        .collect::<gpsym::Result<_>>()?;
    models.sort_by_key(|m| m.0);
    println!("{} T-LESS models, seed {seed}, set {set}", models.len());
    let filter = arg_after(&args, "--variants");
    if args.iter().any(|a| a == "--flips") {
        for v in variants_matching(&set, filter.as_deref()) {
            flip_report(&v, &models, &reference, seed)?;
        }
        return Ok(());
    }
    if args.iter().any(|a| a == "--slip") {
        for v in variants_matching(&set, filter.as_deref()) {
            slip_report(&v, &models, &reference, seed)?;
        }
        return Ok(());
    }
    let dump = arg_after(&args, "--dump").map(PathBuf::from);
    let mut table = Vec::new();
    for v in variants_matching(&set, filter.as_deref()) {
        let t0 = Instant::now();
        let opts = ReportOptions {
            unit: v.unit,
            ..ReportOptions::default()
        };
        let results: Vec<(u32, gpsym::report::Analysed, Isometry3<f64>)> = models
            .par_iter()
            .map(|(id, m)| {
                let (p, pose) = (v.make)(m, seed.wrapping_mul(1000) + *id as u64)?;
                let p = p.with_source(format!("obj_{id:06}.ply"));
                if let Some(dir) = &dump {
                    dump_mesh(dir, &v.name, *id, &p)?;
                }
                Ok((*id, analyze_mesh(p, &opts, 0.0)?, pose))
            })
            .collect::<gpsym::Result<_>>()?;
        let found = ModelsInfo::from_reports(
            &results
                .iter()
                .map(|(_, r, _)| (r.report.clone(), r.mesh.bounding_box()))
                .collect::<Vec<_>>(),
        )?;
        let moved = ModelsInfo {
            objects: results
                .iter()
                .filter_map(|(id, _, pose)| {
                    Some((*id, reference.objects.get(id)?.transformed(pose)))
                })
                .collect(),
        };
        let rows = compare(&found, &moved);
        let misses: Vec<String> = rows
            .iter()
            .filter(|r| !r.agrees)
            .map(|r| {
                format!(
                    "obj {} (BOP cat {} / {} discrete, found cat {} / {})",
                    r.obj_id, r.reference_category, r.reference_discrete, r.category, r.discrete
                )
            })
            .collect();
        let agree = rows.len() - misses.len();
        let secs = t0.elapsed().as_secs_f64();
        println!("{:<36} {agree:>2}/{}  ({secs:.1} s)", v.name, rows.len());
        for m in &misses {
            println!("    {m}");
        }
        table.push((v.name, agree, rows.len()));
    }
    println!("\n| variant (seed {seed}) | agreement with BOP |\n|---|---|");
    for (name, agree, n) in table {
        println!("| {name} | {agree}/{n} |");
    }
    Ok(())
}
