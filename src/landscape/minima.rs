//! From terminal samples to distinct, locally refined minima.

use std::collections::HashMap;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use rayon::prelude::*;

use super::Landscape;
use super::descent::Descent;
use crate::so3::Neighbours;

/// How terminal samples are merged and refined.
#[derive(Debug, Clone, PartialEq)]
pub struct MinimaOptions {
    /// Terminal samples closer than this (geodesic rotation angle, radians) belong to the same
    /// minimum (single linkage). Default: 2 × the sample set's covering radius.
    pub merge_radius_rad: f64,
    /// Escape radius (geodesic, radians): a terminal sample with a lower sample within this
    /// radius is not a minimum; its descent continues from the lowest such sample. This
    /// enlarges the neighbourhood only where the greedy descent stalls (narrow valleys of
    /// non-smooth distances such as A(M)GPD, whose k nearest samples all lie on the valley
    /// walls). Default: 3 × the covering radius; 0 disables it.
    pub escape_radius_rad: f64,
    /// Refine each minimum by local pattern search on the continuous distance.
    pub refine: bool,
    /// First step of the pattern search (radians). Default: the covering radius.
    pub initial_step_rad: f64,
    /// The search stops when its step falls below this (radians). Default: 0.05°.
    pub min_step_rad: f64,
    /// At most this many pattern-search rounds.
    pub max_rounds: usize,
    /// Only the `max_refined` lowest minima are refined (the rest keep their sample rotation).
    pub max_refined: usize,
    /// Seed of the per-round random orientation of the search directions (and of
    /// [`confirm_minima`]).
    pub seed: u64,
    /// Random candidates per round of [`confirm_minima`] (default 256).
    pub confirm_candidates: usize,
    /// At most this many rounds of [`confirm_minima`] (default 400).
    pub confirm_rounds: usize,
    /// Plateau-aware minima: a terminal sample is a minimum only if its plateau (the samples
    /// connected to it through the graph whose values are within `plateau_tol` above its
    /// value) has no strictly lower sample; otherwise the descent continues from the lowest
    /// one. Default true.
    pub plateau: bool,
    /// Absolute value tolerance of a plateau (default 0: exactly equal values;
    /// [`validate_landscape`](super::validate_landscape) sets 1e-6 × the value range, above
    /// the f32 rounding of the batched kernels).
    pub plateau_tol: f64,
}

impl MinimaOptions {
    /// The defaults for a sample set with covering radius `covering_radius_deg`: merge radius
    /// 2 × covering radius, escape radius 3 × covering radius, first refinement step =
    /// covering radius, last step 0.05°, 100 refinement rounds, at most 2000 refined minima;
    /// confirmation with 256 candidates × at most 400 rounds; plateau-aware minima with exact
    /// value ties.
    pub fn from_covering_radius_deg(covering_radius_deg: f64) -> MinimaOptions {
        let cov = covering_radius_deg.to_radians();
        MinimaOptions {
            merge_radius_rad: 2.0 * cov,
            escape_radius_rad: 3.0 * cov,
            refine: true,
            initial_step_rad: cov,
            min_step_rad: 0.05f64.to_radians(),
            max_rounds: 100,
            max_refined: 2000,
            seed: 0x6770_7379_6d00_0001,
            confirm_candidates: 256,
            confirm_rounds: 400,
            plateau: true,
            plateau_tol: 0.0,
        }
    }
}

/// One distinct minimum of a landscape.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// Its rotation (refined when `refined`, else the best terminal sample).
    pub rotation: UnitQuaternion<f64>,
    /// The distance there.
    pub value: f64,
    /// The lowest terminal sample of the cluster.
    pub sample: u32,
    /// The terminal samples merged into this minimum (after the escape stage: samples that
    /// are the lowest within the escape radius), by increasing index.
    pub terminals: Vec<u32>,
    /// Number of samples whose descent (escape included) ends in one of `terminals`.
    pub basin_samples: usize,
    /// Whether local refinement ran on it.
    pub refined: bool,
    /// Whether the randomised confirmation search ([`confirm_minima`]) ran on it.
    pub confirmed: bool,
}

/// Union–find with union by smaller root index (deterministic labels).
struct Dsu(Vec<u32>);

impl Dsu {
    fn new(n: usize) -> Self {
        Dsu((0..n as u32).collect())
    }
    fn find(&mut self, mut i: u32) -> u32 {
        while self.0[i as usize] != i {
            let p = self.0[i as usize];
            self.0[i as usize] = self.0[p as usize];
            i = p;
        }
        i
    }
    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.0[hi as usize] = lo;
        }
    }
}

/// Canonical coordinates (w ≥ 0) of a quaternion.
fn canon(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let c = &q.quaternion().coords;
    if c[3] < 0.0 {
        [-c[0], -c[1], -c[2], -c[3]]
    } else {
        [c[0], c[1], c[2], c[3]]
    }
}

fn dot4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Pairs of points (indices into `pts`) within geodesic rotation angle `radius_rad`, passed to
/// `pair`. Brute force for small sets, a 4-D hash grid on the canonical hemisphere otherwise.
fn close_pairs(pts: &[[f64; 4]], radius_rad: f64, mut pair: impl FnMut(usize, usize)) {
    if pts.len() < 2 || radius_rad.is_nan() || radius_rad < 0.0 {
        return;
    }
    // |⟨p, q⟩| ≥ cos(θ/2) ⇔ geodesic angle ≤ θ.
    let cos_half = (0.5 * radius_rad.min(std::f64::consts::PI)).cos();
    if pts.len() <= 3000 || radius_rad >= 1.0 {
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                if dot4(&pts[i], &pts[j]).abs() >= cos_half {
                    pair(i, j);
                }
            }
        }
        return;
    }
    // Chord between same-hemisphere representatives: 2·sin(θ/4).
    let h = 2.0 * (0.25 * radius_rad).sin();
    let cell = |p: &[f64; 4]| -> [i32; 4] { p.map(|x| (x / h).floor() as i32) };
    let mut grid: HashMap<[i32; 4], Vec<u32>> = HashMap::new();
    for (i, p) in pts.iter().enumerate() {
        grid.entry(cell(p)).or_default().push(i as u32);
    }
    let visit = |i: usize, q: &[f64; 4], pair: &mut dyn FnMut(usize, usize)| {
        let c = cell(q);
        for d0 in -1..=1 {
            for d1 in -1..=1 {
                for d2 in -1..=1 {
                    for d3 in -1..=1 {
                        let key = [c[0] + d0, c[1] + d1, c[2] + d2, c[3] + d3];
                        if let Some(list) = grid.get(&key) {
                            for &j in list {
                                let j = j as usize;
                                if j > i && dot4(&pts[i], &pts[j]).abs() >= cos_half {
                                    pair(i, j);
                                }
                            }
                        }
                    }
                }
            }
        }
    };
    for (i, p) in pts.iter().enumerate() {
        visit(i, p, &mut pair);
        // Near the equator w = 0 a neighbour's canonical copy may sit on the other side.
        if p[3] < h {
            let m = p.map(|x| -x);
            visit(i, &m, &mut pair);
        }
    }
}

/// Lets every terminal sample of `descent` escape (see [`MinimaOptions::escape_radius_rad`];
/// the samples within the radius are collected by a breadth-first walk of `neighbours`),
/// clusters the final terminals (single linkage within `opts.merge_radius_rad`), refines the
/// lowest `opts.max_refined` clusters on `distance` (when `opts.refine`), merges refined
/// minima that end up within the merge radius of each other, and returns the minima sorted
/// by value (ties by sample index).
///
/// Deterministic for a given landscape, graph and options (the closure must be too).
pub fn find_minima(
    landscape: &Landscape,
    descent: &Descent,
    neighbours: &Neighbours,
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    opts: &MinimaOptions,
) -> Vec<Minimum> {
    let value = |i: u32| -> f64 {
        let v = landscape
            .values
            .get(i as usize)
            .copied()
            .unwrap_or(f64::INFINITY);
        if v.is_nan() { f64::INFINITY } else { v }
    };
    // Escape stage: a terminal with a lower sample within the escape radius continues from
    // there (to that sample's terminal), until no terminal can escape.
    let hop: HashMap<u32, u32> = descent
        .minima
        .par_iter()
        .filter(|&&t| (t as usize) < landscape.samples.len())
        .map(|&t| {
            let p = if opts.plateau {
                plateau_exit(landscape, descent, neighbours, t, opts.plateau_tol)
            } else {
                t
            };
            let h = if p == t {
                escape_target(landscape, descent, neighbours, t, opts)
            } else {
                p
            };
            (t, h)
        })
        .collect();
    let mut basin: HashMap<u32, u32> = HashMap::new();
    for (&t, &b) in descent.minima.iter().zip(&descent.basin) {
        if !hop.contains_key(&t) {
            continue;
        }
        // Values strictly decrease along hops, so the chain ends.
        let mut end = t;
        while let Some(&h) = hop.get(&end) {
            if h == end {
                break;
            }
            end = h;
        }
        *basin.entry(end).or_default() += b;
    }
    let mut terms: Vec<u32> = basin.keys().copied().collect();
    terms.sort_unstable();
    let pts: Vec<[f64; 4]> = terms
        .iter()
        .map(|&t| canon(&landscape.samples[t as usize]))
        .collect();
    let mut dsu = Dsu::new(terms.len());
    close_pairs(&pts, opts.merge_radius_rad, |a, b| {
        dsu.union(a as u32, b as u32)
    });
    let mut groups: HashMap<u32, Vec<u32>> = HashMap::new();
    for (k, &t) in terms.iter().enumerate() {
        let root = dsu.find(k as u32);
        groups.entry(root).or_default().push(t);
    }
    let mut roots: Vec<u32> = groups.keys().copied().collect();
    roots.sort_unstable();
    let mut minima: Vec<Minimum> = roots
        .into_iter()
        .filter_map(|r| groups.remove(&r))
        .map(|mut members| {
            members.sort_unstable();
            let best = members
                .iter()
                .copied()
                .min_by(|&a, &b| value(a).total_cmp(&value(b)).then(a.cmp(&b)))
                .unwrap_or(0);
            let basin_samples = members
                .iter()
                .map(|t| basin.get(t).copied().unwrap_or(1) as usize)
                .sum();
            Minimum {
                rotation: landscape.samples[best as usize],
                value: value(best),
                sample: best,
                terminals: members,
                basin_samples,
                refined: false,
                confirmed: false,
            }
        })
        .collect();
    sort_minima(&mut minima);
    if opts.refine {
        let n = minima.len().min(opts.max_refined);
        refine_minima(&mut minima[..n], &distance, opts);
        minima = merge_close(minima, opts.merge_radius_rad);
    }
    minima
}

fn sort_minima(minima: &mut [Minimum]) {
    minima.sort_by(|a, b| a.value.total_cmp(&b.value).then(a.sample.cmp(&b.sample)));
}

/// Merges minima whose rotations are within `radius_rad` (single linkage); the merged minimum
/// keeps the lowest member's rotation and value.
pub(crate) fn merge_close(minima: Vec<Minimum>, radius_rad: f64) -> Vec<Minimum> {
    let pts: Vec<[f64; 4]> = minima.iter().map(|m| canon(&m.rotation)).collect();
    let mut dsu = Dsu::new(minima.len());
    close_pairs(&pts, radius_rad, |a, b| dsu.union(a as u32, b as u32));
    // Minima are sorted by value, so each root (smallest index) is its group's lowest member.
    let roots: Vec<u32> = (0..minima.len() as u32).map(|i| dsu.find(i)).collect();
    let mut out: Vec<Minimum> = Vec::new();
    let mut slot: HashMap<u32, usize> = HashMap::new();
    for (m, root) in minima.into_iter().zip(roots) {
        match slot.get(&root) {
            Some(&s) => {
                let target = &mut out[s];
                target.terminals.extend_from_slice(&m.terminals);
                target.basin_samples += m.basin_samples;
                target.confirmed |= m.confirmed;
            }
            None => {
                slot.insert(root, out.len());
                out.push(m);
            }
        }
    }
    for m in &mut out {
        m.terminals.sort_unstable();
        m.terminals.dedup();
    }
    sort_minima(&mut out);
    out
}

/// The 14 pattern directions: ±x, ±y, ±z and the 8 cube diagonals.
fn base_directions() -> [Vector3<f64>; 14] {
    let s = 1.0 / 3f64.sqrt();
    [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(0.0, 0.0, -1.0),
        Vector3::new(s, s, s),
        Vector3::new(s, s, -s),
        Vector3::new(s, -s, s),
        Vector3::new(s, -s, -s),
        Vector3::new(-s, s, s),
        Vector3::new(-s, s, -s),
        Vector3::new(-s, -s, s),
        Vector3::new(-s, -s, -s),
    ]
}

fn random_rotation(rng: &mut Pcg64) -> UnitQuaternion<f64> {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random::<f64>() * std::f64::consts::TAU;
    let u3: f64 = rng.random::<f64>() * std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::new_normalize(Quaternion::new(
        b * u3.cos(),
        a * u2.sin(),
        a * u2.cos(),
        b * u3.sin(),
    ))
}

/// Refines `minima` in place by a batched pattern search on SO(3).
///
/// Each round, every active minimum q tries the 14 rotations exp(s·dᵢ)·q (dᵢ: ±axes and cube
/// diagonals, re-oriented each round by a seeded random rotation), all minima's candidates in
/// one call of `distance`; it moves to the best candidate if that is strictly lower, otherwise
/// its step s halves. A minimum stops when s < `opts.min_step_rad`; the search starts at
/// `opts.initial_step_rad` and runs at most `opts.max_rounds` rounds.
pub fn refine_minima(
    minima: &mut [Minimum],
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    opts: &MinimaOptions,
) {
    if minima.is_empty() {
        return;
    }
    let dirs = base_directions();
    let mut rng = Pcg64::seed_from_u64(opts.seed);
    let start = if opts.initial_step_rad.is_finite() && opts.initial_step_rad > 0.0 {
        opts.initial_step_rad
    } else {
        0.05
    };
    let mut step = vec![start; minima.len()];
    let mut cands: Vec<UnitQuaternion<f64>> = Vec::new();
    let mut owners: Vec<usize> = Vec::new();
    for _ in 0..opts.max_rounds {
        let orient = random_rotation(&mut rng);
        cands.clear();
        owners.clear();
        for (m, (min, &s)) in minima.iter().zip(&step).enumerate() {
            if s < opts.min_step_rad {
                continue;
            }
            for d in &dirs {
                let axis = orient * d * s;
                cands.push(UnitQuaternion::from_scaled_axis(axis) * min.rotation);
                owners.push(m);
            }
        }
        if cands.is_empty() {
            break;
        }
        let vals = distance(&cands);
        // Best candidate per owner (first best wins: deterministic).
        let mut best: Vec<Option<(f64, usize)>> = vec![None; minima.len()];
        for (c, &m) in owners.iter().enumerate() {
            let v = vals.get(c).copied().unwrap_or(f64::INFINITY);
            if v.is_nan() {
                continue;
            }
            if best[m].is_none_or(|(bv, _)| v < bv) {
                best[m] = Some((v, c));
            }
        }
        let mut touched = vec![false; minima.len()];
        for &m in &owners {
            if touched[m] {
                continue;
            }
            touched[m] = true;
            match best[m] {
                Some((v, c)) if v < minima[m].value => {
                    minima[m].value = v;
                    minima[m].rotation = cands[c];
                }
                _ => step[m] *= 0.5,
            }
        }
    }
    for m in minima.iter_mut() {
        m.refined = true;
    }
}

/// Randomised local search that confirms (or dissolves) suspicious minima in place.
///
/// The pattern search of [`refine_minima`] can stall where a non-smooth distance descends
/// only along a very narrow cone of directions (the valley floors and the flat-bottomed
/// saddles of A(M)GPD at half-turns). Each round, every active minimum q draws
/// `opts.confirm_candidates` rotations exp(ρ·d)·q (d uniform on S², ρ uniform in [0, r]), all
/// minima's candidates in one call of `distance`; q moves to the best one if it is strictly
/// lower and r grows ×1.5 (at most 4 × the start), otherwise r halves. The start radius is
/// `opts.escape_radius_rad` (or the refinement's first step when that is 0); a minimum is done
/// when r < `opts.min_step_rad`, after at most `opts.confirm_rounds` rounds. A true local
/// minimum costs about 10 rounds; a stall walks down to a lower point. Deterministic for a
/// given seed.
pub fn confirm_minima(
    minima: &mut [Minimum],
    distance: impl Fn(&[UnitQuaternion<f64>]) -> Vec<f64>,
    opts: &MinimaOptions,
) {
    if minima.is_empty() || opts.confirm_candidates == 0 {
        return;
    }
    let r0 = [opts.escape_radius_rad, opts.initial_step_rad, 0.05]
        .into_iter()
        .find(|r| r.is_finite() && *r > 0.0)
        .unwrap_or(0.05);
    let mut rng = Pcg64::seed_from_u64(opts.seed ^ 0xC0F1_u64);
    let mut radius = vec![r0; minima.len()];
    let m_per = opts.confirm_candidates;
    let mut cands: Vec<UnitQuaternion<f64>> = Vec::new();
    let mut owners: Vec<usize> = Vec::new();
    for _ in 0..opts.confirm_rounds {
        cands.clear();
        owners.clear();
        for (m, (min, &r)) in minima.iter().zip(&radius).enumerate() {
            if r < opts.min_step_rad {
                continue;
            }
            for _ in 0..m_per {
                let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
                let phi: f64 = rng.random::<f64>() * std::f64::consts::TAU;
                let s = (1.0 - z * z).max(0.0).sqrt();
                let d = Vector3::new(s * phi.cos(), s * phi.sin(), z);
                let rho = r * rng.random::<f64>();
                cands.push(UnitQuaternion::from_scaled_axis(d * rho) * min.rotation);
                owners.push(m);
            }
        }
        if cands.is_empty() {
            break;
        }
        let vals = distance(&cands);
        let mut best: Vec<Option<(f64, usize)>> = vec![None; minima.len()];
        for (c, &m) in owners.iter().enumerate() {
            let v = vals.get(c).copied().unwrap_or(f64::INFINITY);
            if !v.is_nan() && best[m].is_none_or(|(bv, _)| v < bv) {
                best[m] = Some((v, c));
            }
        }
        for (m, b) in best.iter().enumerate() {
            if radius[m] < opts.min_step_rad {
                continue;
            }
            match *b {
                Some((v, c)) if v < minima[m].value => {
                    minima[m].value = v;
                    minima[m].rotation = cands[c];
                    radius[m] = (radius[m] * 1.5).min(4.0 * r0);
                }
                _ => radius[m] *= 0.5,
            }
        }
    }
    for m in minima.iter_mut() {
        m.confirmed = true;
    }
}

/// Most samples one plateau flood fill visits.
const PLATEAU_MAX_VISIT: usize = 200_000;

/// The terminal that terminal `t` drains to across its plateau: flood-fills the samples
/// connected to `t` whose values are ≤ v_t + `tol`; if one of them is strictly lower than
/// `t` (by the (value, index) key of the descent), the descent continues from the lowest one
/// (its terminal), else `t` is a minimum. Visits at most `PLATEAU_MAX_VISIT` samples.
fn plateau_exit(
    landscape: &Landscape,
    descent: &Descent,
    neighbours: &Neighbours,
    t: u32,
    tol: f64,
) -> u32 {
    let n = landscape.samples.len();
    let value = |i: u32| -> f64 {
        let v = landscape
            .values
            .get(i as usize)
            .copied()
            .unwrap_or(f64::NAN);
        if v.is_nan() { f64::INFINITY } else { v }
    };
    let vt = value(t);
    if !vt.is_finite() || (t as usize) >= n {
        return t;
    }
    let level = vt + tol.max(0.0);
    let mut best = (vt, t);
    let mut seen: std::collections::HashSet<u32> = std::collections::HashSet::new();
    seen.insert(t);
    let mut stack = vec![t];
    while let Some(i) = stack.pop() {
        if seen.len() >= PLATEAU_MAX_VISIT {
            break;
        }
        for &j in neighbours.neighbours(i as usize) {
            if j as usize >= n || !seen.insert(j) {
                continue;
            }
            let vj = value(j);
            if vj > level {
                continue;
            }
            if vj < best.0 || (vj == best.0 && j < best.1) {
                best = (vj, j);
            }
            stack.push(j);
        }
    }
    if best.1 == t {
        return t;
    }
    // The lowest plateau sample may itself descend further; its terminal is lower than `t`
    // or equal to it in value with a smaller index, so hop chains strictly decrease.
    let end = descent.terminal.get(best.1 as usize).copied().unwrap_or(t);
    if (value(end), end) < (vt, t) { end } else { t }
}

/// Most samples one escape search visits.
const ESCAPE_MAX_VISIT: usize = 20_000;

/// The terminal sample that terminal `t` escapes to: the terminal of the lowest sample within
/// the escape radius of `t` if that sample is lower than `t`, else `t` itself.
fn escape_target(
    landscape: &Landscape,
    descent: &Descent,
    neighbours: &Neighbours,
    t: u32,
    opts: &MinimaOptions,
) -> u32 {
    let r = opts.escape_radius_rad;
    if r.is_nan() || r <= 0.0 {
        return t;
    }
    let n = landscape.samples.len();
    let key = |i: u32| -> (f64, u32) {
        let v = landscape
            .values
            .get(i as usize)
            .copied()
            .unwrap_or(f64::NAN);
        (if v.is_nan() { f64::INFINITY } else { v }, i)
    };
    let less = |a: (f64, u32), b: (f64, u32)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
    let Some(qt) = landscape.samples.get(t as usize) else {
        return t;
    };
    let ct = canon(qt);
    let cos_half = (0.5 * r.min(std::f64::consts::PI)).cos();
    let mut best = key(t);
    let mut seen: std::collections::HashSet<u32> = std::collections::HashSet::new();
    seen.insert(t);
    let mut frontier = vec![t];
    while !frontier.is_empty() && seen.len() < ESCAPE_MAX_VISIT {
        let mut next = Vec::new();
        for &i in &frontier {
            for &j in neighbours.neighbours(i as usize) {
                if j as usize >= n || !seen.insert(j) {
                    continue;
                }
                if dot4(&ct, &canon(&landscape.samples[j as usize])).abs() < cos_half {
                    continue;
                }
                let kj = key(j);
                if less(kj, best) {
                    best = kj;
                }
                next.push(j);
            }
        }
        frontier = next;
    }
    if best.1 == t {
        t
    } else {
        descent.terminal.get(best.1 as usize).copied().unwrap_or(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::super_fibonacci;

    #[test]
    fn grid_pairs_match_brute_force() {
        // 5000 points > the brute-force limit: the hash grid must find exactly the same pairs.
        let q = super_fibonacci(5000);
        let pts: Vec<[f64; 4]> = q.iter().map(canon).collect();
        let r = 0.2;
        let mut grid = Vec::new();
        close_pairs(&pts, r, |a, b| grid.push((a.min(b), a.max(b))));
        grid.sort_unstable();
        grid.dedup();
        let cos_half = (0.5f64 * r).cos();
        let mut brute = Vec::new();
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                if dot4(&pts[i], &pts[j]).abs() >= cos_half {
                    brute.push((i, j));
                }
            }
        }
        assert!(!brute.is_empty());
        assert_eq!(grid, brute);
    }
}
