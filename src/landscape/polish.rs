//! Sphere descent: a continuous local optimiser for non-smooth distances on SO(3).
//!
//! A(M)GPD is a sum (or maximum) of norms. Where a primitive sits exactly on its ground-truth
//! counterpart the distance has a V-shaped kink, and around a half-turn about a long axis the
//! only descending directions form a cone a fraction of a degree wide about the valley floor
//! (the rotation about that axis), while every other direction rises linearly. Pattern search
//! with a fixed set of directions and random search both stall there, on a saddle.
//!
//! Sphere descent does not guess directions: around the current rotation q it *minimises* the
//! distance over the whole sphere of rotations { exp(r·u)·q : u ∈ S² } (a 2-D problem: the best
//! of a Fibonacci set of directions, then a pattern search on S² down to a tiny angular step),
//! and moves there when that is strictly lower. Otherwise the radius halves; q is reported as a
//! minimum when no sphere of radius between `radius_max` and `radius_min` holds a strictly
//! lower point. This is the definition of a local minimum (at the resolution `radius_min`), so
//! a genuine minimum is never moved; a saddle or a narrow valley is left along its floor.
//!
//! A maximum (MGPD) also has non-strict minima: curves of (numerically) equal values, tens of
//! degrees long. A point of such a plateau is a minimum only if the plateau has no strictly
//! lower neighbour. [`polish_minima`] finds out by flood-filling the plateau on a fine local
//! lattice (the connected lattice points within a small tolerance of the minimum's value);
//! if it reaches a strictly lower point, the descent goes on from there.
//!
//! Entry point: [`polish_minima`] with [`PolishOptions`].

use nalgebra::{UnitQuaternion, Vector3};

use super::minima::Minimum;
use crate::so3::fibonacci_sphere;

/// Tuning of [`polish_minima`].
#[derive(Debug, Clone, PartialEq)]
pub struct PolishOptions {
    /// First (and largest) sphere radius, radians: moves never exceed it.
    pub radius_max_rad: f64,
    /// The search stops when the radius falls below this (radians).
    pub radius_min_rad: f64,
    /// Directions of the initial probe of each sphere (a Fibonacci set on S²).
    pub probe_directions: usize,
    /// The pattern search on S² stops below this angular step (radians).
    pub angle_min_rad: f64,
    /// A move needs a drop of more than `drop_rel`·|value| + `drop_abs` (f32 kernels round at
    /// ~1e-7 relative; this keeps rounding noise from walking along flat directions).
    pub drop_rel: f64,
    /// Absolute part of the drop threshold.
    pub drop_abs: f64,
    /// At most this many rounds (one call of the distance per round, all minima together).
    pub max_rounds: usize,
    /// Spacing of the plateau lattice (radians).
    pub lattice_step_rad: f64,
    /// Plateau tolerance (absolute, units of the distance): lattice points within this above
    /// a minimum's value are on its plateau. 0 (the default) disables the plateau search;
    /// [`validate_landscape`](super::validate_landscape) sets 0.25 × value range × lattice
    /// step (a Lipschitz bound: every A(M)GPD has slope ≤ its largest primitive radius ≤
    /// its value range per radian, so a lattice point within one step of an exactly flat set
    /// is within this tolerance of it).
    pub flat_tol: f64,
    /// At most this many lattice points per minimum and plateau search.
    pub lattice_max_points: usize,
    /// The lattice reaches at most this far from the minimum (radians).
    pub lattice_max_extent_rad: f64,
}

impl PolishOptions {
    /// Defaults for a sample set with covering radius `covering_radius_deg`: radii from the
    /// covering radius down to 0.1°, 96 probe directions, angular steps down to 1e-4 rad, a
    /// drop threshold of 1e-6 relative, at most 3000 rounds; plateau lattice of 0.1° steps,
    /// at most 200 000 points within 180°, plateau search off (`flat_tol` 0).
    pub fn from_covering_radius_deg(covering_radius_deg: f64) -> PolishOptions {
        let cov = covering_radius_deg.to_radians();
        let min = 0.1f64.to_radians();
        PolishOptions {
            radius_max_rad: if cov.is_finite() && cov > min {
                cov
            } else {
                4.0 * min
            },
            radius_min_rad: min,
            probe_directions: 96,
            angle_min_rad: 1e-4,
            drop_rel: 1e-6,
            drop_abs: 1e-12,
            max_rounds: 3000,
            lattice_step_rad: 0.1f64.to_radians(),
            flat_tol: 0.0,
            lattice_max_points: 200_000,
            lattice_max_extent_rad: std::f64::consts::PI,
        }
    }
}

/// A unit vector orthogonal to `u` (deterministic).
fn orthogonal(u: &Vector3<f64>) -> Vector3<f64> {
    let a = if u.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t = a - u * u.dot(&a);
    let n = t.norm();
    if n > 0.0 { t / n } else { Vector3::z() }
}

/// Directions of the pattern search on S² (a star around the current direction).
const PATTERN: usize = 12;
/// Turn of the pattern star per round (radians).
const GOLDEN_ANGLE: f64 = 2.399_963_229_728_653;

/// Minimisation of the distance over the sphere { exp(r·u)·q : u ∈ S² } (optionally over the
/// directions with u·f ≥ `min_dot` only): a Fibonacci probe, then a pattern search on S².
#[derive(Clone, Copy)]
struct SphereSearch {
    radius: f64,
    forward: Option<(Vector3<f64>, f64)>,
    phase: SPhase,
}

#[derive(Clone, Copy)]
enum SPhase {
    Probe,
    Pattern {
        u: Vector3<f64>,
        gu: f64,
        sigma: f64,
    },
    /// The sphere's minimum (`None`: no admissible direction had a finite value).
    Done(Option<(Vector3<f64>, f64)>),
}

impl SphereSearch {
    fn new(radius: f64, forward: Option<(Vector3<f64>, f64)>) -> Self {
        SphereSearch {
            radius,
            forward,
            phase: SPhase::Probe,
        }
    }

    fn admissible(&self, w: &Vector3<f64>) -> bool {
        self.forward.is_none_or(|(f, min_dot)| w.dot(&f) >= min_dot)
    }

    /// Candidate directions of the next round.
    fn propose(
        &self,
        dirs: &[Vector3<f64>],
        spin: &UnitQuaternion<f64>,
        phase: f64,
        out: &mut Vec<Vector3<f64>>,
    ) {
        match self.phase {
            SPhase::Probe => {
                out.extend(dirs.iter().map(|d| spin * d).filter(|w| self.admissible(w)))
            }
            SPhase::Pattern { u, sigma, .. } => {
                let t1 = orthogonal(&u);
                let t2 = u.cross(&t1);
                let (s, c) = sigma.sin_cos();
                // The star turns every round: a max of several terms can descend only inside
                // a narrow cone that a fixed star would keep missing.
                for k in 0..PATTERN {
                    let a = std::f64::consts::TAU * k as f64 / PATTERN as f64 + phase;
                    let w = (u * c + (t1 * a.cos() + t2 * a.sin()) * s).normalize();
                    if self.admissible(&w) {
                        out.push(w);
                    }
                }
            }
            SPhase::Done(_) => {}
        }
    }

    /// Takes the best of the proposed candidates (`None` when none had a value).
    fn consume(&mut self, best: Option<(f64, Vector3<f64>)>, sigma0: f64, angle_min: f64) {
        self.phase = match (self.phase, best) {
            (SPhase::Probe, Some((v, w))) => SPhase::Pattern {
                u: w,
                gu: v,
                sigma: sigma0,
            },
            (SPhase::Probe, None) => SPhase::Done(None),
            (SPhase::Pattern { u, gu, sigma }, b) => {
                let (u, gu, sigma) = match b {
                    Some((v, w)) if v < gu => (w, v, sigma),
                    _ => (u, gu, 0.5 * sigma),
                };
                if sigma < angle_min {
                    SPhase::Done(Some((u, gu)))
                } else {
                    SPhase::Pattern { u, gu, sigma }
                }
            }
            (done, _) => done,
        };
    }
}

/// Sphere descent of every minimum in lockstep (no plateau search).
fn sphere_descent(
    minima: &mut [Minimum],
    active: &[bool],
    distance: &impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    opts: &PolishOptions,
) {
    let dirs = fibonacci_sphere(opts.probe_directions.max(8));
    // Angular spacing of the probe set: the first pattern step.
    let sigma0 = (4.0 * std::f64::consts::PI / dirs.len() as f64).sqrt();
    let r_max = opts.radius_max_rad.max(opts.radius_min_rad);
    let drop = |v: f64| opts.drop_rel * v.abs() + opts.drop_abs;
    let mut searches: Vec<Option<SphereSearch>> = minima
        .iter()
        .zip(active)
        .map(|(m, &a)| (a && m.value.is_finite()).then(|| SphereSearch::new(r_max, None)))
        .collect();
    let mut cands: Vec<UnitQuaternion<f64>> = Vec::new();
    let mut cand_dirs: Vec<Vector3<f64>> = Vec::new();
    let mut owners: Vec<usize> = Vec::new();
    let mut buf: Vec<Vector3<f64>> = Vec::new();
    for round in 0..opts.max_rounds {
        cands.clear();
        cand_dirs.clear();
        owners.clear();
        // A different, fixed orientation of the probe set each round (no shared blind spot).
        let spin = UnitQuaternion::from_scaled_axis(Vector3::new(0.7, 1.3, 2.1) * round as f64);
        for (m, (min, s)) in minima.iter().zip(&searches).enumerate() {
            let Some(s) = s else { continue };
            buf.clear();
            s.propose(&dirs, &spin, GOLDEN_ANGLE * round as f64, &mut buf);
            for u in &buf {
                cands.push(UnitQuaternion::from_scaled_axis(u * s.radius) * min.rotation);
                cand_dirs.push(*u);
                owners.push(m);
            }
        }
        if searches.iter().all(Option::is_none) {
            break;
        }
        let vals = if cands.is_empty() {
            Vec::new()
        } else {
            distance(&cands)
        };
        // Best candidate per minimum (first best wins: deterministic).
        let mut best: Vec<Option<(f64, Vector3<f64>)>> = vec![None; minima.len()];
        for (c, &m) in owners.iter().enumerate() {
            let v = vals.get(c).copied().unwrap_or(f64::NAN);
            if !v.is_nan() && best[m].is_none_or(|(bv, _)| v < bv) {
                best[m] = Some((v, cand_dirs[c]));
            }
        }
        for (m, slot) in searches.iter_mut().enumerate() {
            let Some(s) = slot else { continue };
            s.consume(best[m], sigma0, opts.angle_min_rad);
            let SPhase::Done(result) = s.phase else {
                continue;
            };
            let v0 = minima[m].value;
            let r = s.radius;
            *slot = match result {
                Some((u, gu)) if gu < v0 - drop(v0) => {
                    minima[m].rotation =
                        UnitQuaternion::from_scaled_axis(u * r) * minima[m].rotation;
                    minima[m].value = gu;
                    Some(SphereSearch::new((2.0 * r).min(r_max), None))
                }
                _ if 0.5 * r >= opts.radius_min_rad => Some(SphereSearch::new(0.5 * r, None)),
                _ => None,
            };
        }
    }
}

/// A plateau flood fill on the lattice { exp(h·k)·q0 : k ∈ Z³ } around one minimum.
struct Flood {
    q0: UnitQuaternion<f64>,
    v0: f64,
    seen: std::collections::HashSet<[i32; 3]>,
    frontier: Vec<[i32; 3]>,
    exit: Option<(f64, UnitQuaternion<f64>)>,
}

/// Flood-fills each active minimum's plateau (lattice points connected to it with values
/// ≤ v0 + `flat_tol`), all minima in lockstep, one distance call per lattice layer. Returns,
/// per minimum, the first lattice point found strictly below v0 − `flat_tol` (a plateau
/// exit), if any.
fn plateau_exits(
    minima: &[Minimum],
    active: &[bool],
    distance: &impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    opts: &PolishOptions,
) -> Vec<Option<(f64, UnitQuaternion<f64>)>> {
    let h = opts.lattice_step_rad;
    let tol = opts.flat_tol;
    let mut floods: Vec<Option<Flood>> = minima
        .iter()
        .zip(active)
        .map(|(m, &a)| {
            (a && m.value.is_finite() && tol > 0.0 && h > 0.0).then(|| Flood {
                q0: m.rotation,
                v0: m.value,
                seen: std::iter::once([0, 0, 0]).collect(),
                frontier: vec![[0, 0, 0]],
                exit: None,
            })
        })
        .collect();
    let max_k = (opts.lattice_max_extent_rad / h.max(1e-12)).min(1e6) as i32;
    let at = |f: &Flood, k: &[i32; 3]| {
        UnitQuaternion::from_scaled_axis(Vector3::new(k[0] as f64, k[1] as f64, k[2] as f64) * h)
            * f.q0
    };
    let mut keys: Vec<[i32; 3]> = Vec::new();
    let mut cands: Vec<UnitQuaternion<f64>> = Vec::new();
    let mut owners: Vec<usize> = Vec::new();
    loop {
        keys.clear();
        cands.clear();
        owners.clear();
        for (m, slot) in floods.iter_mut().enumerate() {
            let Some(f) = slot else { continue };
            if f.exit.is_some() || f.frontier.is_empty() || f.seen.len() >= opts.lattice_max_points
            {
                continue;
            }
            let frontier = std::mem::take(&mut f.frontier);
            for k in &frontier {
                for d in 0..3 {
                    for s in [-1, 1] {
                        let mut n = *k;
                        n[d] += s;
                        if n[d].abs() > max_k || !f.seen.insert(n) {
                            continue;
                        }
                        cands.push(at(f, &n));
                        keys.push(n);
                        owners.push(m);
                    }
                }
            }
        }
        if cands.is_empty() {
            break;
        }
        let vals = distance(&cands);
        for (c, &m) in owners.iter().enumerate() {
            let Some(f) = floods[m].as_mut() else {
                continue;
            };
            let v = vals.get(c).copied().unwrap_or(f64::NAN);
            if v.is_nan() || v > f.v0 + tol {
                continue;
            }
            if v < f.v0 - tol && f.exit.is_none_or(|(bv, _)| v < bv) {
                f.exit = Some((v, cands[c]));
            }
            f.frontier.push(keys[c]);
        }
    }
    floods.into_iter().map(|f| f.and_then(|f| f.exit)).collect()
}

/// Polishes `minima` in place on `distance` (ground truth identity, one value per rotation):
/// sphere descent (module docs), then, when `opts.flat_tol` > 0, a plateau search.
///
/// 1. **Sphere descent.** Minimise the distance on the sphere of radius r around q; move
///    there when it is strictly lower (drop > `drop_rel`·|v| + `drop_abs`) and double r (at
///    most `radius_max_rad`), else halve r, down to `radius_min_rad`.
/// 2. **Plateau search.** Flood-fill the lattice points (spacing `lattice_step_rad`)
///    connected to q whose values are ≤ v + `flat_tol`. If one is below v − `flat_tol`, q was
///    a plateau point, not a minimum: it moves there and step 1 runs again (at most 8
///    times). Otherwise q stays: a genuine minimum, strict or not.
///
/// Each minimum keeps its rotation unless a strictly lower one is found; `value` follows the
/// rotation. All minima advance in lockstep, one batched call of `distance` per round.
/// Deterministic.
///
/// # Examples
///
/// ```
/// use gpsym::landscape::{polish_minima, Minimum, PolishOptions};
/// use nalgebra::{UnitQuaternion, Vector3};
///
/// // d(R) = the geodesic angle of R: the only minimum is the identity.
/// let f = |r: &[UnitQuaternion<f64>]| r.iter().map(|q| q.angle()).collect::<Vec<f64>>();
/// let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.02, -0.01, 0.03));
/// let mut m = vec![Minimum {
///     rotation: q,
///     value: q.angle(),
///     sample: 0,
///     terminals: vec![0],
///     basin_samples: 1,
///     refined: true,
///     confirmed: false,
/// }];
/// polish_minima(&mut m, f, &PolishOptions::from_covering_radius_deg(5.0));
/// assert!(m[0].value < 0.2f64.to_radians());
/// ```
pub fn polish_minima(
    minima: &mut [Minimum],
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    opts: &PolishOptions,
) {
    if minima.is_empty() {
        return;
    }
    let mut active = vec![true; minima.len()];
    for _ in 0..8 {
        sphere_descent(minima, &active, &distance, opts);
        if opts.flat_tol <= 0.0 {
            return;
        }
        let exits = plateau_exits(minima, &active, &distance, opts);
        let mut any = false;
        for ((m, a), e) in minima.iter_mut().zip(active.iter_mut()).zip(exits) {
            match e {
                Some((v, q)) if v < m.value => {
                    m.rotation = q;
                    m.value = v;
                    any = true;
                }
                _ => *a = false,
            }
        }
        if !any {
            return;
        }
    }
}
