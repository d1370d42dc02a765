//! The k-nearest-neighbour graph of a rotation set under the geodesic metric (q ≡ −q).

use nalgebra::UnitQuaternion;
use rayon::prelude::*;

use super::kdtree::{KdTree, dist2};
use super::rotation::canonical_coords;

/// Extra candidates fetched beyond k + 1, so that near-ties at the k-th place can be ordered
/// by index.
const EXTRA: usize = 2;
/// Candidate radius of a leaf = RADIUS_DM·d_m(c) + RADIUS_RHO·ρ (see `Ctx::leaf`).
const RADIUS_DM: f32 = 1.0;
const RADIUS_RHO: f32 = 1.0;
/// Safety factor on the m-th distance carried over from the previous leaf.
const HINT_MARGIN: f32 = 1.05;
/// Squared-chord slack that covers the f32 rounding of the tree: coordinates are rounded by
/// ≤ 6e-8 and the f32 squared distance has a relative error of a few 1e-7.
fn tie_slack(d2: f64) -> f64 {
    2e-6 * d2 + 2e-7
}
/// Below this many samples the graph is built by a linear scan.
const BRUTE_FORCE_MAX: usize = 64;
/// Leaf size of the neighbour tree (the samples of one leaf share a candidate set).
const TREE_LEAF: usize = 8;
/// Flag bit marking a mirrored (−q) copy in the tree.
const MIRROR: u32 = 1 << 31;
/// Mirror band = this many times the expected k-th-neighbour chord.
const BAND_FACTOR: f64 = 3.0;

/// For every sample, the indices of its `k` nearest other samples under the geodesic metric of
/// SO(3) (θ = 2·acos|⟨q_i, q_j⟩|, so q and −q are the same rotation and distances wrap
/// correctly at θ = π).
///
/// Lists are sorted by increasing distance; exact ties are ordered by index, so the graph is
/// fully deterministic (distances are re-ranked in f64; ties are resolved among all candidates
/// within the f32 tree's rounding slack of the k-th distance). Other samples at the same
/// rotation (duplicates) count as neighbours; the sample itself never does. When there are
/// fewer than k + 1 samples, each list holds all n − 1 others.
///
/// **Method.** Samples are put in their canonical hemisphere (w ≥ 0) and stored in a 4-D f32
/// k-d tree, together with mirrored copies −q of the samples in the band w < δ, where δ is 3×
/// the expected k-th-neighbour chord for a uniform set of this size. A canonical neighbour
/// outside the band has its antipode at w ≤ −δ, i.e. at chord ≥ δ from any canonical query,
/// so one k-NN query per sample is exact whenever its k-th chord is ≤ δ; otherwise (sparse or
/// clustered sets) the sample is also queried as −q and the results merged. The samples of one
/// tree leaf (≤ 8) share one candidate set, gathered by a single radius query around their
/// centroid; each sample then filters it with a provable bound on its m-th distance, and falls
/// back to its own k-NN query whenever the candidate ball is not provably large enough. Leaves
/// run in parallel on rayon. Sample indices are `u32`; at most 2³¹ − 1 samples are used.
///
/// # Examples
///
/// ```
/// use gpsym::so3::{geodesic_angle, super_fibonacci, Neighbours};
///
/// let q = super_fibonacci(2000);
/// let nb = Neighbours::build(&q, 12);
/// assert_eq!(nb.k(), 12);
/// let first = nb.neighbours(0);
/// assert_eq!(first.len(), 12);
/// let d0 = geodesic_angle(&q[0], &q[first[0] as usize]);
/// let d11 = geodesic_angle(&q[0], &q[first[11] as usize]);
/// assert!(d0 <= d11);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Neighbours {
    k: usize,
    indices: Vec<u32>,
}

impl Neighbours {
    /// Builds the k-nearest-neighbour lists of `samples`.
    pub fn build(samples: &[UnitQuaternion<f64>], k: usize) -> Neighbours {
        let n = samples.len().min((MIRROR - 1) as usize);
        let samples = &samples[..n];
        let k_eff = k.min(n.saturating_sub(1));
        if k_eff == 0 {
            return Neighbours {
                k: 0,
                indices: Vec::new(),
            };
        }
        let canon: Vec<[f64; 4]> = samples.par_iter().map(canonical_coords).collect();
        let mut indices = vec![0u32; n * k_eff];
        if n <= BRUTE_FORCE_MAX {
            indices
                .par_chunks_mut(k_eff)
                .enumerate()
                .for_each(|(i, out)| brute_force_row(&canon, i, out));
            return Neighbours { k: k_eff, indices };
        }

        // Expected k-th neighbour rotation angle for a uniform set: (θ − sin θ)/π ≈ θ³/(6π) = k/n.
        let theta_k = (6.0 * std::f64::consts::PI * k_eff as f64 / n as f64).cbrt();
        let band = BAND_FACTOR * 2.0 * (0.25 * theta_k.min(std::f64::consts::PI)).sin();
        let mut entries: Vec<(u32, [f32; 4])> = Vec::with_capacity(n + n / 4);
        for (i, c) in canon.iter().enumerate() {
            let p = c.map(|x| x as f32);
            entries.push((i as u32, p));
            if c[3] < band {
                entries.push((i as u32 | MIRROR, p.map(|x| -x)));
            }
        }
        let tree = KdTree::with_leaf_size(entries, TREE_LEAF);
        let band2 = band * band;

        // Canonical samples in tree order (for memory locality of the queries).
        let order: Vec<u32> = tree
            .ids()
            .iter()
            .copied()
            .filter(|id| id & MIRROR == 0)
            .collect();
        let fetch = k_eff + 1 + EXTRA;
        let leaves = tree.leaf_ranges();
        let ids = tree.ids();
        let pts = tree.points();
        let mut rows = vec![0u32; n * k_eff];
        {
            // One output chunk per leaf: its canonical samples, in tree order.
            let mut chunks: Vec<&mut [u32]> = Vec::with_capacity(leaves.len());
            let mut rest: &mut [u32] = &mut rows;
            for &(lo, hi) in &leaves {
                let count = ids[lo..hi].iter().filter(|id| *id & MIRROR == 0).count();
                let (a, b) = std::mem::take(&mut rest).split_at_mut(count * k_eff);
                chunks.push(a);
                rest = b;
            }
            let ctx = Ctx {
                tree: &tree,
                canon: &canon,
                k: k_eff,
                fetch,
                band2,
            };
            chunks
                .into_par_iter()
                .zip(leaves.par_iter())
                .for_each_init(Scratch::default, |scratch, (chunk, &(lo, hi))| {
                    ctx.leaf(lo, hi, pts, ids, chunk, scratch)
                });
        }
        // Position of each sample in `order`, then gather into index order.
        let mut pos = vec![0u32; n];
        for (p, &id) in order.iter().enumerate() {
            if let Some(slot) = pos.get_mut(id as usize) {
                *slot = p as u32;
            }
        }
        indices
            .par_chunks_mut(k_eff)
            .zip(pos.par_iter())
            .for_each(|(out, &p)| {
                let start = p as usize * k_eff;
                if let Some(src) = rows.get(start..start + k_eff) {
                    out.copy_from_slice(src);
                }
            });
        Neighbours { k: k_eff, indices }
    }

    /// The neighbour count per sample (`min(k, n − 1)`).
    pub fn k(&self) -> usize {
        self.k
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.indices.len().checked_div(self.k).unwrap_or(0)
    }

    /// True when there are no lists (no samples, or a single sample, or k = 0).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The neighbours of sample `i`, nearest first; empty when `i` is out of range.
    pub fn neighbours(&self, i: usize) -> &[u32] {
        let start = i.saturating_mul(self.k);
        self.indices
            .get(start..start.saturating_add(self.k))
            .unwrap_or(&[])
    }

    /// All lists, row-major (`len() × k()`).
    pub fn as_flat(&self) -> &[u32] {
        &self.indices
    }
}

/// Shared state of the all-k-NN pass.
struct Ctx<'a> {
    tree: &'a KdTree<4>,
    canon: &'a [[f64; 4]],
    k: usize,
    fetch: usize,
    band2: f64,
}

/// Per-thread buffers.
#[derive(Default)]
struct Scratch {
    found: Vec<(f32, u32)>,
    cand: Vec<(f64, u32)>,
    cpos: [Vec<f32>; 4],
    cid: Vec<u32>,
    dist: Vec<f32>,
    keys: Vec<u64>,
    cand_pos: Vec<u32>,
    queries: Vec<usize>,
    /// Largest m-th distance of the previous leaf (see `Ctx::leaf`).
    dm_hint: Option<f32>,
}

impl Ctx<'_> {
    /// Neighbour lists of the canonical samples of one leaf [lo, hi).
    ///
    /// All of them share one candidate set, the tree points within R = d̂ + ρ of c, where c is
    /// the centroid of the leaf's samples, ρ their largest distance to c and d̂ an estimate of
    /// the m-th-neighbour distance (m = k + 1 + EXTRA). For a sample p at ‖p − c‖ = e, the m
    /// nearest candidates are its true m nearest tree points whenever d_m(p) + e ≤ R (the ball
    /// of radius d_m(p) around p then lies inside the candidate ball); that is checked per
    /// sample, and a sample that fails it runs its own k-NN query, so the result is exact.
    fn leaf(
        &self,
        lo: usize,
        hi: usize,
        pts: &[[f32; 4]],
        ids: &[u32],
        chunk: &mut [u32],
        s: &mut Scratch,
    ) {
        s.queries.clear();
        s.queries.extend((lo..hi).filter(|&p| ids[p] & MIRROR == 0));
        if s.queries.is_empty() {
            return;
        }
        let mut c = [0f32; 4];
        for &p in &s.queries {
            for (ci, x) in c.iter_mut().zip(pts[p]) {
                *ci += x;
            }
        }
        let inv = 1.0 / s.queries.len() as f32;
        c = c.map(|x| x * inv);
        let rho = s
            .queries
            .iter()
            .map(|&p| dist2(&pts[p], &c).sqrt())
            .fold(0f32, f32::max);
        // Scale of the m-th neighbour distance here: the previous (adjacent, in tree order)
        // leaf's largest m-th distance when it needed no fallback, else c's own m-th distance.
        // Either way the result is exact (see `covered` below); this only sets the cost.
        let d_mc = match s.dm_hint.take() {
            Some(h) => h * HINT_MARGIN,
            None => {
                self.tree.nearest_n(&c, self.fetch, &mut s.found);
                if s.found.len() < self.fetch {
                    f32::INFINITY
                } else {
                    s.found.last().map_or(f32::INFINITY, |x| x.0.sqrt())
                }
            }
        };
        let radius = (RADIUS_DM * d_mc + RADIUS_RHO * rho) * (1.0 + 1e-5) + 1e-6;
        let mut leaf_dm = 0f32;
        let mut fallbacks = 0usize;
        s.cand_pos.clear();
        {
            let cand_pos = &mut s.cand_pos;
            self.tree
                .visit_within(&c, radius * radius, |pos, _| cand_pos.push(pos as u32));
        }
        for v in s.cpos.iter_mut() {
            v.clear();
        }
        s.cid.clear();
        for &pos in &s.cand_pos {
            let p = pts[pos as usize];
            for (d, v) in s.cpos.iter_mut().enumerate() {
                v.push(p[d]);
            }
            s.cid.push(ids[pos as usize]);
        }
        let n_cand = s.cid.len();
        let mut prev: Option<([f32; 4], f32)> = None;
        for qi in 0..s.queries.len() {
            let p = s.queries[qi];
            let row_start = qi * self.k;
            let q = pts[p];
            let e = dist2(&q, &c).sqrt();
            // Keep only candidates within a likely bound of d_m(p): d_m(c) + ‖p − c‖ (a proven
            // bound when d_m(c) is exact), or d_m(p′) + ‖p − p′‖ for the previous sample p′.
            // Any threshold is safe: with ≥ m survivors their m smallest are the m smallest of
            // the candidate set, and with fewer the sample falls back to its own query.
            let bound = match prev {
                Some((qp, dp)) => (d_mc + e).min(dp + dist2(&q, &qp).sqrt()),
                None => d_mc + e,
            };
            let tau = {
                let t = bound * (1.0 + 1e-5) + 1e-7;
                t * t
            };
            s.dist.clear();
            s.dist.resize(n_cand, 0.0);
            {
                let [x, y, z, w] = &s.cpos;
                let (x, y, z, w) = (&x[..n_cand], &y[..n_cand], &z[..n_cand], &w[..n_cand]);
                for (j, d) in s.dist.iter_mut().enumerate() {
                    let (a, b, cc, ee) = (x[j] - q[0], y[j] - q[1], z[j] - q[2], w[j] - q[3]);
                    *d = a * a + b * b + cc * cc + ee * ee;
                }
            }
            // Branch-free filter into (distance bits, id) keys: for non-negative floats the bit
            // pattern orders like the value, so (d, id) order is plain u64 order.
            s.keys.clear();
            s.keys.resize(n_cand, 0);
            let mut len = 0usize;
            for (j, &d) in s.dist.iter().enumerate() {
                s.keys[len] = ((d.to_bits() as u64) << 32) | s.cid[j] as u64;
                len += (d <= tau) as usize;
            }
            s.keys.truncate(len);
            if s.keys.len() > self.fetch {
                s.keys.select_nth_unstable(self.fetch - 1);
                s.keys.truncate(self.fetch);
            }
            s.keys.sort_unstable();
            s.found.clear();
            s.found.extend(
                s.keys
                    .iter()
                    .map(|&key| (f32::from_bits((key >> 32) as u32), key as u32)),
            );
            // Exact only if the ball of radius d_m(p) around p lies inside the candidate ball.
            let covered = s.found.len() == self.fetch
                && s.found
                    .last()
                    .is_some_and(|x| x.0.sqrt() + e <= radius * (1.0 - 1e-5));
            if !covered {
                fallbacks += 1;
                self.tree.nearest_n(&q, self.fetch, &mut s.found);
            }
            prev = match s.found.last() {
                Some(x) if s.found.len() == self.fetch => Some((q, x.0.sqrt())),
                _ => None,
            };
            leaf_dm = leaf_dm.max(prev.map_or(f32::INFINITY, |p| p.1));
            let Some(row) = chunk.get_mut(row_start..row_start + self.k) else {
                continue;
            };
            self.finish_row(ids[p] as usize, row, s);
        }
        s.dm_hint = (fallbacks == 0 && leaf_dm.is_finite()).then_some(leaf_dm);
    }

    /// Re-ranks the f32 candidates in `s.found` in f64 for sample `i`, handles the rare
    /// cross-equator and tie cases with extra tree queries, and writes the row.
    fn finish_row(&self, i: usize, row: &mut [u32], s: &mut Scratch) {
        let Some(qi) = self.canon.get(i) else { return };
        let qf = qi.map(|x| x as f32);
        let qm = qf.map(|x| -x);
        let k = self.k;
        // Fast path: when every gap among the first k + 1 other candidates exceeds twice the
        // f32 rounding error and the k-th lies inside the mirror band, the f32 order is the
        // exact order and no f64 re-ranking is needed. (Below chord² 1.9 a sample cannot occur
        // twice, as ‖q − s‖² + ‖q + s‖² = 4.)
        if s.found.len() == self.fetch {
            let mut prev = -1.0f64;
            let mut ok = true;
            let mut n_others = 0usize;
            for &(d, raw) in s.found.iter() {
                if (raw & !MIRROR) as usize == i {
                    continue;
                }
                let d = d as f64;
                if n_others > 0 && d - prev <= tie_slack(d) {
                    ok = false;
                    break;
                }
                if n_others == k - 1 && (d + 2.0 * tie_slack(d) > self.band2 || d > 1.9) {
                    ok = false;
                    break;
                }
                prev = d;
                n_others += 1;
                if n_others == k + 1 {
                    break;
                }
            }
            if ok && n_others == k + 1 {
                let others = s
                    .found
                    .iter()
                    .filter(|x| (x.1 & !MIRROR) as usize != i)
                    .map(|x| x.1 & !MIRROR);
                for (slot, j) in row.iter_mut().zip(others) {
                    *slot = j;
                }
                return;
            }
        }
        s.cand.clear();
        let mut last = s.found.last().map_or(f32::INFINITY, |x| x.0);
        let mut full = s.found.len() == self.fetch;
        push_candidates(&s.found, i, self.canon, &mut s.cand);
        let mut kth = s.cand.get(k - 1).map_or(f64::INFINITY, |c| c.0);
        let mut both_signs = false;
        if kth + 2.0 * tie_slack(kth) > self.band2 {
            // A neighbour may sit across the equator outside the band: query −q as well.
            both_signs = true;
            self.tree.nearest_n(&qm, self.fetch, &mut s.found);
            last = last.min(s.found.last().map_or(f32::INFINITY, |x| x.0));
            full = full || s.found.len() == self.fetch;
            push_candidates(&s.found, i, self.canon, &mut s.cand);
            kth = s.cand.get(k - 1).map_or(f64::INFINITY, |c| c.0);
        }
        // The fetched set might end inside a tie band of the k-th distance: gather everything
        // up to it (plus slack) and re-rank.
        if full && (last as f64) <= kth + tie_slack(kth) {
            let r2 = (kth + 2.0 * tie_slack(kth)) as f32;
            s.cand.clear();
            s.found.clear();
            self.tree.within(&qf, r2, &mut s.found);
            if both_signs {
                self.tree.within(&qm, r2, &mut s.found);
            }
            push_candidates(&s.found, i, self.canon, &mut s.cand);
        }
        for (slot, c) in row.iter_mut().zip(s.cand.iter()) {
            *slot = c.1;
        }
    }
}

/// Adds tree results (minus the query sample itself) as f64-ranked candidates, then sorts by
/// (distance, index) and removes repeated indices.
fn push_candidates(
    found: &[(f32, u32)],
    self_index: usize,
    canon: &[[f64; 4]],
    cand: &mut Vec<(f64, u32)>,
) {
    for &(_, raw) in found {
        let j = raw & !MIRROR;
        if j as usize == self_index {
            continue;
        }
        let (Some(a), Some(b)) = (canon.get(self_index), canon.get(j as usize)) else {
            continue;
        };
        cand.push((chord2(a, b), j));
    }
    sort_dedup(cand);
}

/// Squared chord between the nearer signs of two canonical quaternions, in f64.
fn chord2(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let mut minus = 0.0;
    let mut plus = 0.0;
    for k in 0..4 {
        minus += (a[k] - b[k]) * (a[k] - b[k]);
        plus += (a[k] + b[k]) * (a[k] + b[k]);
    }
    minus.min(plus)
}

/// Sorts candidates by (distance, index) and drops repeated indices (q and −q of one sample).
fn sort_dedup(c: &mut Vec<(f64, u32)>) {
    c.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut seen_last: Option<u32> = None;
    c.retain(|x| {
        // Duplicated indices carry the same f64 distance, so they are adjacent after sorting.
        let keep = seen_last != Some(x.1);
        seen_last = Some(x.1);
        keep
    });
}

fn brute_force_row(canon: &[[f64; 4]], i: usize, out: &mut [u32]) {
    let Some(qi) = canon.get(i) else { return };
    let mut cand: Vec<(f64, u32)> = canon
        .iter()
        .enumerate()
        .filter(|(j, _)| *j != i)
        .map(|(j, qj)| (chord2(qi, qj), j as u32))
        .collect();
    sort_dedup(&mut cand);
    for (slot, c) in out.iter_mut().zip(cand.iter()) {
        *slot = c.1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::{geodesic_angle, hopf_grid, super_fibonacci};

    fn brute(samples: &[UnitQuaternion<f64>], k: usize) -> Vec<Vec<u32>> {
        let canon: Vec<[f64; 4]> = samples.iter().map(canonical_coords).collect();
        (0..samples.len())
            .map(|i| {
                let mut row = vec![0u32; k];
                brute_force_row(&canon, i, &mut row);
                row
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_super_fibonacci() {
        let q = super_fibonacci(3000);
        let nb = Neighbours::build(&q, 14);
        let bf = brute(&q, 14);
        for (i, row) in bf.iter().enumerate() {
            assert_eq!(nb.neighbours(i), &row[..], "sample {i}");
        }
    }

    #[test]
    fn matches_brute_force_on_hopf_ties() {
        // The Hopf grid has many exactly equal distances: ties must be ordered by index.
        let q = hopf_grid(1);
        let nb = Neighbours::build(&q, 16);
        let bf = brute(&q, 16);
        let mut mismatched = 0;
        for (i, row) in bf.iter().enumerate() {
            if nb.neighbours(i) != &row[..] {
                mismatched += 1;
            }
        }
        assert_eq!(mismatched, 0);
    }

    #[test]
    fn matches_brute_force_on_clustered_sets() {
        // A dense cluster near the identity, a dense cluster of half-turns (w ≈ 0, both signs)
        // and a sparse uniform background: exercises the shared-candidate fallbacks, the
        // mirror band and the both-signs path.
        use crate::so3::covering::random_rotation;
        use rand::SeedableRng;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(17);
        let mut q: Vec<UnitQuaternion<f64>> = Vec::new();
        for _ in 0..3000 {
            let r = random_rotation(&mut rng);
            q.push(UnitQuaternion::from_scaled_axis(r.scaled_axis() * 0.02));
        }
        for _ in 0..2000 {
            let r = random_rotation(&mut rng);
            let axis = nalgebra::Vector3::new(0.01, 0.02, 1.0) + r.scaled_axis() * 0.01;
            let e = nalgebra::Unit::new_normalize(axis);
            let sign = if q.len().is_multiple_of(2) { 1.0 } else { -1.0 };
            q.push(UnitQuaternion::from_axis_angle(
                &e,
                sign * (std::f64::consts::PI - 0.01),
            ));
        }
        for _ in 0..150 {
            q.push(random_rotation(&mut rng));
        }
        for k in [1usize, 12, 16] {
            let nb = Neighbours::build(&q, k);
            let bf = brute(&q, k);
            for (i, row) in bf.iter().enumerate() {
                assert_eq!(nb.neighbours(i), &row[..], "k {k} sample {i}");
            }
        }
    }

    #[test]
    fn neighbour_distances_and_symmetry() {
        let n = 20_000;
        let q = super_fibonacci(n);
        let k = 12;
        let nb = Neighbours::build(&q, k);
        assert_eq!(nb.len(), n);
        // Expected k-NN radius for a uniform set: vol(ball θ) = (θ − sin θ)/π ≈ k/n.
        let mut max_d = 0.0f64;
        let mut symmetric = 0usize;
        for i in 0..n {
            let row = nb.neighbours(i);
            assert_eq!(row.len(), k);
            let mut prev = 0.0;
            for &j in row {
                assert_ne!(j as usize, i);
                let d = geodesic_angle(&q[i], &q[j as usize]);
                assert!(d + 1e-12 >= prev, "sorted");
                prev = d;
                max_d = max_d.max(d);
                if nb.neighbours(j as usize).contains(&(i as u32)) {
                    symmetric += 1;
                }
            }
        }
        // Covering radius at 2·10⁴ ≈ 1.4 × 6.3°; the 12th neighbour is within ~2.5× of it.
        assert!(
            max_d.to_degrees() < 20.0,
            "max neighbour distance {}",
            max_d.to_degrees()
        );
        let frac = symmetric as f64 / (n * k) as f64;
        assert!(frac > 0.8, "symmetric fraction {frac}");
    }

    #[test]
    fn antipodal_identification() {
        // Rotations by ±(π − ε) about one axis are 2ε apart; a sign flip must not matter.
        let axis = nalgebra::Vector3::z_axis();
        let eps = 0.01;
        let mut q: Vec<UnitQuaternion<f64>> = super_fibonacci(500);
        let a = q.len();
        q.push(UnitQuaternion::from_axis_angle(
            &axis,
            std::f64::consts::PI - eps,
        ));
        q.push(UnitQuaternion::from_axis_angle(
            &axis,
            -(std::f64::consts::PI - eps),
        ));
        let b = q.len() - 1;
        // And an explicit −q copy of sample 3.
        q.push(UnitQuaternion::new_unchecked(-q[3].into_inner()));
        let c = q.len() - 1;
        let nb = Neighbours::build(&q, 6);
        assert_eq!(nb.neighbours(a)[0] as usize, b);
        assert_eq!(nb.neighbours(b)[0] as usize, a);
        assert_eq!(nb.neighbours(3)[0] as usize, c);
        assert_eq!(nb.neighbours(c)[0] as usize, 3);
    }

    #[test]
    fn small_and_degenerate_inputs() {
        assert!(Neighbours::build(&[], 5).is_empty());
        assert!(Neighbours::build(&[UnitQuaternion::identity()], 5).is_empty());
        let q = super_fibonacci(5);
        let nb = Neighbours::build(&q, 10);
        assert_eq!(nb.k(), 4);
        assert_eq!(nb.neighbours(2).len(), 4);
        assert!(nb.neighbours(99).is_empty());
        // Deterministic.
        let q = super_fibonacci(5000);
        assert_eq!(Neighbours::build(&q, 8), Neighbours::build(&q, 8));
    }
}
