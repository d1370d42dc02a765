//! The candidate search and refinement: the axis directions worth testing, from the inertia
//! structure; a cheap screen of each at the orders up to 6; the best ones clustered into seeds;
//! and each seed's axis line refined (direction, then position) around the order decision of
//! `order.rs`.
//!
//! Entry points: [`Ctx::search`] (every detection of a mesh, and the seeds rejected on the way)
//! and [`Ctx::refine_offset`] (the final refinement of a lone axis); the helpers [`Ctx::rot`]
//! and [`large_turns`].

use super::analysis::{Ctx, Detection, REFINE_CAP, REFINE_PROBES};
use super::closure::canonical;
use super::evidence::RejectedSeed;
use super::refine::{AxisLine, line_score, perpendicular_basis, refine_line};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// Probe points of a screening truncated mean: the candidates' second stage, the unique
/// principal axis's scan over every order, and [`Ctx::refinement_angles`].
const SCREEN_PROBES: usize = 256;
/// Distances are capped at this (units of d) in a screening truncated mean.
const SCREEN_CAP: f64 = 0.03;
/// The most seed directions the screened candidates are clustered into (the unique principal
/// axis of a degenerate pair may add one more).
const MAX_SEEDS: usize = 6;
/// A candidate direction of the screen.
struct Candidate {
    dir: Unit<Vector3<f64>>,
    /// The orders screened.
    orders: Vec<u32>,
}

impl Candidate {
    fn new(dir: Unit<Vector3<f64>>, orders: &[u32]) -> Candidate {
        Candidate {
            dir,
            orders: orders.to_vec(),
        }
    }
}

/// A candidate that passed the screen: its best order and that order's score.
struct Screened {
    dir: Unit<Vector3<f64>>,
    score: f64,
    order: u32,
}

/// The inertia structure the candidates come from: which principal variances count as equal
/// (within 12 % of the largest), and the principal axes with a canonical sign.
#[derive(Debug, Clone, Copy)]
struct Inertia {
    degenerate_01: bool,
    degenerate_12: bool,
    /// The principal axes, variances ascending, each with its largest component positive. The
    /// exact moments of a symmetric shape leave an eigenvector's sign (and a degenerate pair's
    /// vectors) to rounding, which differs with the scale; with the sign fixed, only the
    /// well-defined axes are used.
    axes: [Unit<Vector3<f64>>; 3],
}

impl Inertia {
    fn of(pa: &crate::mesh::PrincipalAxes) -> Inertia {
        let v = pa.variances;
        let scale = v[2].max(1e-300);
        let tau = 0.12;
        Inertia {
            degenerate_01: (v[1] - v[0]) / scale < tau,
            degenerate_12: (v[2] - v[1]) / scale < tau,
            axes: pa.axes.map(canonical),
        }
    }
}

/// A seed of the refinement: direction and screened order.
type Seed = (Unit<Vector3<f64>>, u32);

impl Ctx<'_> {
    pub(super) fn rot(line: &AxisLine, angle: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&line.dir, angle)
    }

    /// Candidate axis directions with the orders worth testing, from the inertia structure:
    /// every symmetry maps the principal axes onto themselves, so with three distinct variances
    /// only 2-fold flips about the principal axes are possible; with one degenerate pair, any
    /// order about the unique axis and flips in the degenerate plane; with full degeneracy,
    /// anything (searched over a hemisphere).
    pub(super) fn search(
        &self,
        pa: &crate::mesh::PrincipalAxes,
    ) -> (Vec<Detection>, Vec<RejectedSeed>) {
        let inertia = Inertia::of(pa);
        let screened: Vec<Screened> = self
            .candidates(inertia)
            .par_iter()
            .filter_map(|c| self.screen(c))
            .collect();
        let seeds = self.seeds(&screened, inertia);
        self.refine_seeds(&seeds)
    }

    /// The candidate directions, from the inertia structure ([`Ctx::search`]).
    fn candidates(&self, inertia: Inertia) -> Vec<Candidate> {
        let axes = &inertia.axes;
        // Screening looks at orders up to 6: smaller angles move the surface too little to tell
        // a symmetry from a near miss. Higher orders are decided on the refined line.
        let all_orders: Vec<u32> = (2..=self.opts.max_order.min(6)).collect();
        let mut candidates: Vec<Candidate> = Vec::new();
        let cone = |e: &Unit<Vector3<f64>>, orders: &[u32], out: &mut Vec<Candidate>| {
            out.push(Candidate::new(*e, orders));
            let (u, w) = perpendicular_basis(e);
            // Out to 0.35 rad (20°): asymmetric details tilt the inertia frame off the axes of
            // the symmetric part (T-LESS obj 11: its flip axis lies 13° from a principal axis).
            for ring in [0.05f64, 0.10, 0.15, 0.20, 0.25, 0.30, 0.35] {
                let n = (ring * 60.0) as usize;
                for k in 0..n {
                    let phi = TAU * k as f64 / n as f64;
                    let d = e.into_inner()
                        + (u.into_inner() * phi.cos() + w.into_inner() * phi.sin()) * ring;
                    out.push(Candidate::new(Unit::new_normalize(d), orders));
                }
            }
        };
        let circle = |e: &Unit<Vector3<f64>>, out: &mut Vec<Candidate>| {
            let (u, w) = perpendicular_basis(e);
            for k in 0..360 {
                let phi = PI * k as f64 / 360.0;
                out.push(Candidate::new(
                    Unit::new_normalize(u.into_inner() * phi.cos() + w.into_inner() * phi.sin()),
                    &[2],
                ));
            }
        };
        match (inertia.degenerate_01, inertia.degenerate_12) {
            (true, true) => {
                for d in crate::so3::fibonacci_sphere(6000)
                    .into_iter()
                    .filter(|d| d.z > 0.0 || (d.z == 0.0 && d.y >= 0.0))
                {
                    candidates.push(Candidate::new(Unit::new_normalize(d), &[2, 3, 4, 5, 6]));
                }
                // No principal axis is defined (the exact moments of a cube or a regular prism
                // leave its eigenvectors to rounding, which differs with the scale): the cones
                // go about the model's own axes, where CAD puts symmetry axes.
                for a in [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()] {
                    cone(&a, &all_orders, &mut candidates);
                }
            }
            (true, false) => {
                cone(&axes[2], &all_orders, &mut candidates);
                circle(&axes[2], &mut candidates);
            }
            (false, true) => {
                cone(&axes[0], &all_orders, &mut candidates);
                circle(&axes[0], &mut candidates);
            }
            (false, false) => {
                for a in axes {
                    cone(a, &[2], &mut candidates);
                }
            }
        }
        candidates
    }

    /// Screens a candidate on the line through the centroid: its best order by a cheap
    /// truncated mean, when that passes the screening bound.
    fn screen(&self, c: &Candidate) -> Option<Screened> {
        let (dir, orders) = (&c.dir, &c.orders);
        let line = AxisLine {
            dir: *dir,
            offset: Vector3::zeros(),
        };
        let best = orders
            .iter()
            .map(|&n| -> (f64, u32) {
                let r = Self::rot(&line, TAU / n as f64);
                // Two stages: most candidates are rejected on a couple of dozen points.
                let quick = self.test.truncated_mean(
                    &r,
                    &line.offset,
                    48,
                    SCREEN_CAP,
                    1.25 * self.screen_max,
                );
                if quick > 1.25 * self.screen_max {
                    return (f64::INFINITY, n);
                }
                (
                    self.test.truncated_mean(
                        &r,
                        &line.offset,
                        SCREEN_PROBES,
                        SCREEN_CAP,
                        self.screen_max,
                    ),
                    n,
                )
            })
            .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
        (best.0 < self.screen_max).then_some(Screened {
            dir: *dir,
            score: best.0,
            order: best.1,
        })
    }

    /// The screened directions clustered into seeds (unsigned, best first, 8° apart, at most
    /// [`MAX_SEEDS`]), and the unique principal axis of a degenerate pair at its best order.
    fn seeds(&self, screened: &[Screened], inertia: Inertia) -> Vec<Seed> {
        let mut order: Vec<usize> = (0..screened.len()).collect();
        order.sort_by(|&a, &b| {
            screened[a]
                .score
                .total_cmp(&screened[b].score)
                .then(a.cmp(&b))
        });
        let mut seeds: Vec<Seed> = Vec::new();
        for i in order {
            let d = screened[i].dir;
            if seeds
                .iter()
                .all(|s| s.0.dot(&d).abs() < (8f64).to_radians().cos())
            {
                seeds.push((d, screened[i].order));
                if seeds.len() == MAX_SEEDS {
                    break;
                }
            }
        }
        // The unique principal axis of a degenerate pair may carry any order, also ones with no
        // divisor up to 6 (7, 11, 13, ...) that the screen above does not look at: seed it with
        // its best order over the whole range.
        let unique = match (inertia.degenerate_01, inertia.degenerate_12) {
            (true, false) => Some(inertia.axes[2]),
            (false, true) => Some(inertia.axes[0]),
            _ => None,
        };
        if let Some(e) = unique
            && seeds
                .iter()
                .all(|s| s.0.dot(&e).abs() < (8f64).to_radians().cos())
        {
            let line = AxisLine {
                dir: e,
                offset: Vector3::zeros(),
            };
            let best = (2..=self.opts.max_order)
                .map(|n| {
                    (
                        self.test.truncated_mean(
                            &Self::rot(&line, TAU / n as f64),
                            &line.offset,
                            SCREEN_PROBES,
                            SCREEN_CAP,
                            self.screen_max,
                        ),
                        n,
                    )
                })
                .fold((f64::INFINITY, 2), |a, b| if b.0 < a.0 { b } else { a });
            if best.0 < self.screen_max {
                seeds.insert(0, (e, best.1));
            }
        }
        seeds
    }

    /// Refines and decides the seeds, best first, two at a time (a seed within 8° of a line
    /// already found is skipped); returns the distinct detections and the rejected seeds.
    fn refine_seeds(&self, seeds: &[Seed]) -> (Vec<Detection>, Vec<RejectedSeed>) {
        let mut out: Vec<Detection> = Vec::new();
        let mut rejected: Vec<RejectedSeed> = Vec::new();
        for chunk in seeds.chunks(2) {
            let todo: Vec<Seed> = chunk
                .iter()
                .copied()
                .filter(|(d, _)| {
                    out.iter()
                        .all(|o| o.line.dir.dot(d).abs() < (8f64).to_radians().cos())
                })
                .collect();
            let decided: Vec<(RejectedSeed, Option<Detection>)> = todo
                .par_iter()
                .map(|&(d, n)| ((d, n), self.redetect(d, n)))
                .collect();
            for (seed, detection) in decided {
                match detection {
                    Some(det) => out.push(det),
                    None => rejected.push(seed),
                }
            }
        }
        // Refinement can pull two seeds onto one line: keep the better, and a resolved order
        // before a provisional continuous one.
        out.sort_by(|a, b| {
            a.provisional
                .cmp(&b.provisional)
                .then(a.residual.total_cmp(&b.residual))
        });
        let mut unique: Vec<Detection> = Vec::new();
        for d in out {
            if unique
                .iter()
                .all(|u| u.line.dir.dot(&d.line.dir).abs() < (3f64).to_radians().cos())
            {
                unique.push(d);
            }
        }
        (unique, rejected)
    }

    /// Refines an axis direction (screened best at order `screen_order`) and decides its order.
    fn redetect(&self, dir: Unit<Vector3<f64>>, screen_order: u32) -> Option<Detection> {
        let start = AxisLine {
            dir,
            offset: Vector3::zeros(),
        };
        let screen_order = screen_order.max(2);
        // A seed screened at an order above 6 (the unique principal axis, screened over every
        // order) refines only on the turns of its own group: the loose screen passes a half
        // turn of a 13-flute column, and refining on it tilted the axis 0.33°.
        let mut angle_set: Vec<f64> = self
            .refinement_angles(&start)
            .into_iter()
            .filter(|&a| {
                let m = (TAU / a).round() as u32;
                screen_order <= 6 || (m >= 2 && screen_order.is_multiple_of(m))
            })
            .collect();
        let seed_angle = TAU / screen_order as f64;
        // Without a quarter, third or half turn, refine on the screened order's own large
        // turns: its generator alone moves the surface too little to hold the direction.
        let candidate_turns = if angle_set.iter().any(|&a| a >= TAU / 4.0 - 1e-9) {
            vec![seed_angle]
        } else {
            large_turns(screen_order)
        };
        for a in candidate_turns {
            if !angle_set.iter().any(|b| (a - b).abs() < 1e-9) {
                angle_set.push(a);
            }
        }
        // A seed that only passed at a small angle (order > 6) is refined on that angle alone.
        // Cheap gate: the seed must improve to a plausible score on a small probe set first.
        let (coarse, coarse_score) =
            refine_line(self.test, start, &angle_set, false, 300, REFINE_CAP, 0.02);
        let (coarse, _) = self.within_gate(coarse, coarse_score, &angle_set, 300)?;
        let (line, score) = refine_line(
            self.test,
            coarse,
            &angle_set,
            false,
            REFINE_PROBES,
            REFINE_CAP,
            0.005,
        );
        let (line, score) = self.within_gate(line, score, &angle_set, REFINE_PROBES)?;
        let line = AxisLine {
            dir: canonical(line.dir),
            offset: line.offset,
        };
        let mut provisional = None;
        if score <= self.refined_max {
            match self.decide_order(line) {
                Some(d) if d.provisional => provisional = Some(d),
                Some(d) => return Some(self.refine_on_large_turns(d, &angle_set)),
                None => {}
            }
        }
        // The centroid can sit off the axis (asymmetric features shift the mass): move the line.
        let line = self.move_line(line, &angle_set);
        match self.decide_order(line) {
            Some(d) if !d.provisional => Some(self.refine_on_large_turns(d, &angle_set)),
            moved => provisional
                .or(moved)
                .or_else(|| self.last_tries(line, &angle_set)),
        }
    }

    /// The last tries for a line that moving did not make pass but that lands nearly well
    /// enough (its score within 1.5 × the refined bound): [`refine_jointly`](Self::refine_jointly),
    /// then [`refine_by_icp`](Self::refine_by_icp).
    fn last_tries(&self, line: AxisLine, angles: &[f64]) -> Option<Detection> {
        let score = line_score(self.test, &line, angles, REFINE_PROBES, REFINE_CAP);
        if score > 1.5 * self.refined_max {
            return None;
        }
        self.refine_jointly(line, angles)
            .or_else(|| self.refine_by_icp(line, angles))
    }

    /// Direction and position refined together, then the order decided. The alternation of
    /// direction and offset refinements stalls on a tilted line off the centroid (T-LESS obj 12
    /// with vertex noise: 0.6° and 0.5 % d).
    fn refine_jointly(&self, line: AxisLine, angles: &[f64]) -> Option<Detection> {
        let (joint, _) = refine_line(
            self.test,
            line,
            angles,
            true,
            REFINE_PROBES,
            REFINE_CAP,
            0.003,
        );
        let joint = AxisLine {
            dir: canonical(joint.dir),
            offset: joint.offset,
        };
        self.decide_order(joint)
            .filter(|d| !d.provisional)
            .map(|d| self.refine_on_large_turns(d, angles))
    }

    /// The last try, after [`refine_jointly`](Self::refine_jointly): ICP on the whole line
    /// ([`SymmetryTest::line_step`]) on the large angles, then the order decided. Nelder–Mead
    /// on the truncated mean follows a valley of tilted lines through the
    /// wrong point when the centroid is off the axis (a point cloud's centroid is its surface's:
    /// T-LESS obj 12's 20 000-point cloud, 1.4 % d and 3° off). Only about a surface's
    /// centroid: a solid's axes lie within 0.8 % d of its volume centroid (every T-LESS
    /// variant), where the joint refinement reaches, and on noisy meshes ICP only made a
    /// near-flip pass (T-LESS obj 21, seed 13: three rows lost).
    fn refine_by_icp(&self, mut line: AxisLine, angles: &[f64]) -> Option<Detection> {
        if !self.surface_centred {
            return None;
        }
        let angles_for_icp = large_angles_or_half_turn(angles);
        for _ in 0..ICP_STEPS {
            let steps: Vec<_> = angles_for_icp
                .iter()
                .filter_map(|&a| {
                    self.test
                        .line_step(&line.dir, &line.offset, a, REFINE_PROBES, ICP_INLIER)
                })
                .collect();
            if steps.is_empty() {
                return None;
            }
            let dir = Unit::new_normalize(
                steps
                    .iter()
                    .map(|(d, _)| d.into_inner())
                    .sum::<Vector3<f64>>(),
            );
            let mut offset =
                steps.iter().map(|(_, o)| *o).sum::<Vector3<f64>>() / steps.len() as f64;
            offset -= dir.into_inner() * dir.dot(&offset);
            let moved =
                (dir.into_inner() - line.dir.into_inner()).norm() + (offset - line.offset).norm();
            line = AxisLine { dir, offset };
            if moved < 1e-5 {
                break;
            }
        }
        let line = AxisLine {
            dir: canonical(line.dir),
            offset: line.offset,
        };
        self.decide_order(line)
            .filter(|d| !d.provisional)
            .map(|d| self.refine_on_large_turns(d, angles))
    }

    /// `line` and its refinement `score` when that passes the gate (2 × the refined bound), else
    /// the line moved off the centroid by ICP offset steps, with its score, when that one passes,
    /// else `None`: asymmetric
    /// features shift the centroid off an axis (T-LESS obj 12 and 26: 0.5–1 % d on their
    /// perturbed copies), and a half turn about a line 1 % d away moves the surface by 2 % d.
    fn within_gate(
        &self,
        line: AxisLine,
        score: f64,
        angles: &[f64],
        n_probe: usize,
    ) -> Option<(AxisLine, f64)> {
        let gate = 2.0 * self.refined_max;
        if score <= gate {
            return Some((line, score));
        }
        let moved = self.offset_steps(line, angles, n_probe);
        let moved_score = line_score(self.test, &moved, angles, n_probe, REFINE_CAP);
        (moved_score <= gate && moved.offset.norm() <= self.opts.criteria.max_axis_offset)
            .then_some((moved, moved_score))
    }

    /// Four ICP offset updates of `line` on the large angles among `angles` (a half turn
    /// without any), the direction kept.
    fn offset_steps(&self, mut line: AxisLine, angles: &[f64], n_probe: usize) -> AxisLine {
        let angles_for_offset = large_angles_or_half_turn(angles);
        for _ in 0..4 {
            let mut o = Vector3::zeros();
            for &a in &angles_for_offset {
                o += self
                    .test
                    .offset_step(&line.dir, &line.offset, a, n_probe, 0.02);
            }
            line.offset = o / angles_for_offset.len() as f64;
        }
        line
    }

    /// A line refined on a small angle only (an order above 4 found by screening at 2π/n) is
    /// refined again, once its order n is known, on the rotations of C_n nearest to a half, a
    /// third and a quarter turn, and its order decided again: a small rotation moves the surface
    /// too little to hold the direction, and the larger powers of 2π/n then land worse than
    /// the generator. The new line replaces the old one when it keeps the order.
    fn refine_on_large_turns(&self, d: Detection, refined_on: &[f64]) -> Detection {
        let Some(n) = d.order else { return d };
        let turns = large_turns(n);
        if turns
            .iter()
            .all(|t| refined_on.iter().any(|a| (a - t).abs() < 1e-9))
        {
            return d;
        }
        let (line, _) = refine_line(
            self.test,
            d.line,
            &turns,
            false,
            REFINE_PROBES,
            REFINE_CAP,
            0.003,
        );
        let line = AxisLine {
            dir: canonical(line.dir),
            offset: line.offset,
        };
        match self.decide_order(line) {
            Some(better) if better.order == d.order => better,
            _ => d,
        }
    }

    /// Moves the axis line to where the rotated surface lands best: ICP-style offset updates
    /// alternating with a direction refinement.
    fn move_line(&self, mut line: AxisLine, angles: &[f64]) -> AxisLine {
        for round in 0..2 {
            line = self.offset_steps(line, angles, REFINE_PROBES);
            if round == 0 {
                let (l, _) = refine_line(
                    self.test,
                    line,
                    angles,
                    false,
                    REFINE_PROBES,
                    REFINE_CAP,
                    0.003,
                );
                line = l;
            }
        }
        AxisLine {
            dir: canonical(line.dir),
            offset: line.offset,
        }
    }

    /// Final refinement of a lone axis: the line may move off the centroid. A finite order n
    /// refines on its rotations nearest to a half, a third and a quarter turn: the generator
    /// 2π/n of a high order moves the surface too little to hold the direction (a 21-tooth
    /// gear's axis tilted 0.3° on 2π/21 and then passed only as 3-fold).
    pub(super) fn refine_offset(&self, d: Detection) -> Option<Detection> {
        let angles = match d.order {
            None => vec![PI, TAU / 3.0, 1.0],
            Some(n) => large_turns(n),
        };
        let line = self.move_line(d.line, &angles);
        match self.decide_order(line) {
            Some(moved) if !moved.provisional || d.provisional => Some(moved),
            _ => Some(d),
        }
    }

    /// The angles to refine a line on: the passing ones among 180°, 120°, 90° (large angles
    /// constrain the axis best), else the largest passing angle 2π/n.
    fn refinement_angles(&self, line: &AxisLine) -> Vec<f64> {
        let screen = |n: u32| {
            let a = TAU / n as f64;
            self.test.truncated_mean(
                &Self::rot(line, a),
                &line.offset,
                SCREEN_PROBES,
                SCREEN_CAP,
                self.screen_max,
            ) < self.screen_max
        };
        let large: Vec<f64> = [2u32, 3, 4]
            .iter()
            .filter(|&&n| screen(n))
            .map(|&n| TAU / n as f64)
            .collect();
        if !large.is_empty() {
            return large;
        }
        // Small angles move little and pass any loose screen: only orders up to 6 guide refinement.
        (5..=6)
            .find(|&n| screen(n))
            .map(|n| vec![TAU / n as f64])
            .unwrap_or_default()
    }
}

/// The angles above 0.5 rad among `angles` (the ones that move a line most), or a half turn
/// when there are none: what the ICP steps of `offset_steps` and `refine_by_icp` align on.
fn large_angles_or_half_turn(angles: &[f64]) -> Vec<f64> {
    let big: Vec<f64> = angles.iter().copied().filter(|a| *a > 0.5).collect();
    if big.is_empty() { vec![PI] } else { big }
}

/// ICP iterations of `refine_by_icp` and its inlier radius (units of d).
const ICP_STEPS: usize = 60;
const ICP_INLIER: f64 = 0.03;

/// The rotations of C_n nearest to a half, a third and a quarter turn (angles, radians): the
/// ones that move the surface most, and so hold an axis direction best in a refinement.
pub(super) fn large_turns(n: u32) -> Vec<f64> {
    let mut steps: Vec<u32> = [2, 3, 4]
        .iter()
        .map(|&part| ((n as f64 / part as f64).round() as u32).max(1))
        .collect();
    steps.dedup();
    steps.iter().map(|&k| TAU * k as f64 / n as f64).collect()
}
