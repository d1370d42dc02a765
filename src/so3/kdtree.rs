//! A small, fast, static k-d tree over f32 points in D dimensions (crate-internal).
//!
//! kiddo's nearest-one query is fast, but its k-NN query allocates and keeps a heap; for the
//! all-k-nearest-neighbour graph of 10⁶ rotations and the 10⁸ nearest-point queries of a
//! batched ADD-S this tree is several times faster. Layout: points are reordered into tree
//! order; the tree is implicit (node i has children 2i and 2i+1, every split at the middle of
//! its range, all leaves at one depth), so a node stores only its split dimension and value, and
//! the tight bounding box of its points, which prunes the nearest-point searches of queries off
//! a sampled surface (not the range search: its queries lie on the surface, where the boxes
//! prune nothing and cost their loads). Construction is deterministic (median selection; rayon only splits the
//! work). Entry points: [`KdTree::nearest_one`], [`KdTree::nearest_within`] (and its
//! distance-only twin [`KdTree::nearest_distance_within`]), [`KdTree::nearest_n`],
//! [`KdTree::within`].

/// Target maximum leaf size.
const LEAF: usize = 12;
/// Subtrees smaller than this are built on one thread.
const PAR_MIN: usize = 1 << 14;

/// Static k-d tree; items are `u32` ids supplied by the caller.
pub(crate) struct KdTree<const D: usize> {
    /// Points in tree order.
    pts: Vec<[f32; D]>,
    /// Id of each point in tree order.
    ids: Vec<u32>,
    /// Split dimension per internal node (heap index, 1-based; index 0 unused).
    dims: Vec<u8>,
    /// Split value per internal node.
    vals: Vec<f32>,
    /// Number of split levels (leaves are at this depth).
    depth: u32,
    /// Tight bounding box (least, greatest corner) of each node's points, heap-indexed like
    /// `dims` and on through the leaves (2^(depth + 1) entries; empty nodes hold an inverted
    /// box, which nothing is near). A node's splitting-plane region reaches into the empty
    /// space around a surface, and the region bound sent a query off a T-LESS surface through
    /// ≈ 20 leaves; its points' box does not, and skips the nodes that hold nothing nearer.
    boxes: Vec<([f32; D], [f32; D])>,
}

impl<const D: usize> KdTree<D> {
    /// Builds the tree over `(id, point)` entries (leaves of at most 12 points).
    pub(crate) fn new(entries: Vec<(u32, [f32; D])>) -> Self {
        Self::with_leaf_size(entries, LEAF)
    }

    /// Builds the tree with leaves of at most `leaf_size` points.
    pub(crate) fn with_leaf_size(entries: Vec<(u32, [f32; D])>, leaf_size: usize) -> Self {
        let n = entries.len();
        let leaf_size = leaf_size.max(1);
        let mut depth = 0u32;
        while (n >> depth) > leaf_size {
            depth += 1;
        }
        let n_internal = 1usize << depth;
        let mut entries = entries;
        let mut splits: Vec<(u32, u8, f32)> = Vec::with_capacity(n_internal);
        build_rec(&mut entries, 1, depth, &mut splits);
        let mut dims = vec![0u8; n_internal];
        let mut vals = vec![0f32; n_internal];
        for (node, d, v) in splits {
            if let (Some(ds), Some(vs)) = (dims.get_mut(node as usize), vals.get_mut(node as usize))
            {
                *ds = d;
                *vs = v;
            }
        }
        let (ids, pts): (Vec<u32>, Vec<[f32; D]>) = entries.into_iter().unzip();
        let empty = ([f32::INFINITY; D], [f32::NEG_INFINITY; D]);
        let mut boxes = vec![empty; 2 << depth];
        node_boxes(&pts, 1, 0, pts.len(), depth, &mut boxes);
        KdTree {
            pts,
            ids,
            dims,
            vals,
            depth,
            boxes,
        }
    }

    /// The leaves as ranges of tree-order positions, in order.
    pub(crate) fn leaf_ranges(&self) -> Vec<(usize, usize)> {
        self.ranges_at_depth(self.depth)
    }

    /// The nodes at `depth` (clamped to the leaf depth) as ranges of tree-order positions.
    pub(crate) fn ranges_at_depth(&self, depth: u32) -> Vec<(usize, usize)> {
        let depth = depth.min(self.depth);
        let mut out = Vec::with_capacity(1usize << depth);
        fn rec(lo: usize, hi: usize, levels: u32, out: &mut Vec<(usize, usize)>) {
            if levels == 0 {
                out.push((lo, hi));
                return;
            }
            let mid = lo + (hi - lo) / 2;
            rec(lo, mid, levels - 1, out);
            rec(mid, hi, levels - 1, out);
        }
        if !self.pts.is_empty() {
            rec(0, self.pts.len(), depth, &mut out);
        }
        out
    }

    /// Points in tree order (same order as [`Self::ids`]).
    pub(crate) fn points(&self) -> &[[f32; D]] {
        &self.pts
    }

    /// Ids in tree order.
    pub(crate) fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// Nearest point: (squared distance, id). (∞, u32::MAX) for an empty tree.
    #[inline]
    pub(crate) fn nearest_one(&self, q: &[f32; D]) -> (f32, u32) {
        if self.pts.is_empty() {
            return (f32::INFINITY, u32::MAX);
        }
        let (d, pos) = self.nearest_one_from(q, 0);
        (d, self.ids.get(pos).copied().unwrap_or(u32::MAX))
    }

    /// Nearest point as (squared distance, tree-order position), starting the search with the
    /// point at position `hint` as the current best (a good hint — e.g. the previous query's
    /// answer for a nearby query — prunes most of the tree). (∞, 0) for an empty tree.
    #[inline]
    pub(crate) fn nearest_one_from(&self, q: &[f32; D], hint: usize) -> (f32, usize) {
        let Some(h) = self.pts.get(hint).or(self.pts.first()) else {
            return (f32::INFINITY, 0);
        };
        let hint = if hint < self.pts.len() { hint } else { 0 };
        let mut best = (dist2(h, q), hint);
        let mut off = [0f32; D];
        self.nearest_rec(q, 1, 0, self.pts.len(), 0, 0.0, &mut off, &mut best);
        best
    }

    /// Nearest point strictly closer than squared distance `r2`, as (squared distance, id);
    /// `None` when there is none. The bound prunes the search from the start, so a query far
    /// from every point costs little.
    #[inline]
    pub(crate) fn nearest_within(&self, q: &[f32; D], r2: f32) -> Option<(f32, u32)> {
        let mut best = (r2, usize::MAX);
        let mut off = [0f32; D];
        self.nearest_rec(q, 1, 0, self.pts.len(), 0, 0.0, &mut off, &mut best);
        if best.1 == usize::MAX {
            return None;
        }
        self.ids.get(best.1).map(|&id| (best.0, id))
    }

    /// [`Self::nearest_within`]'s squared distance alone. The walk is the same; a leaf is
    /// scanned by a branch-free minimum (no index to carry), so the value is the same too.
    #[inline]
    pub(crate) fn nearest_distance_within(&self, q: &[f32; D], r2: f32) -> Option<f32> {
        let mut best = r2;
        let mut off = [0f32; D];
        self.nearest_rec(q, 1, 0, self.pts.len(), 0, 0.0, &mut off, &mut best);
        (best < r2).then_some(best)
    }

    /// The nearest-point walk, near child first, for either kind of [`Best`].
    #[allow(clippy::too_many_arguments)]
    fn nearest_rec<B: Best<D>>(
        &self,
        q: &[f32; D],
        node: usize,
        lo: usize,
        hi: usize,
        level: u32,
        rd: f32,
        off: &mut [f32; D],
        best: &mut B,
    ) {
        if self.box_dist2(node, q) >= best.dist2() {
            return;
        }
        if level == self.depth {
            best.scan_leaf(&self.pts[lo..hi], lo, q);
            return;
        }
        let dim = self.dims[node] as usize;
        let diff = q[dim] - self.vals[node];
        let mid = lo + (hi - lo) / 2;
        let (near, far, nlo, nhi, flo, fhi) = if diff < 0.0 {
            (2 * node, 2 * node + 1, lo, mid, mid, hi)
        } else {
            (2 * node + 1, 2 * node, mid, hi, lo, mid)
        };
        self.nearest_rec(q, near, nlo, nhi, level + 1, rd, off, best);
        let old = off[dim];
        let rd_far = rd - old * old + diff * diff;
        if rd_far < best.dist2() {
            off[dim] = diff;
            self.nearest_rec(q, far, flo, fhi, level + 1, rd_far, off, best);
            off[dim] = old;
        }
    }

    /// Squared distance from `q` to node `node`'s bounding box, summed in the order of
    /// [`dist2`]: rounding is monotonic, so it is never above the `dist2` of a point in the box,
    /// and a node at or beyond the best so far holds nothing strictly closer.
    #[inline(always)]
    fn box_dist2(&self, node: usize, q: &[f32; D]) -> f32 {
        let Some((lo, hi)) = self.boxes.get(node) else {
            return 0.0;
        };
        let mut s = 0.0;
        for k in 0..D {
            let t = (lo[k] - q[k]).max(q[k] - hi[k]).max(0.0);
            s += t * t;
        }
        s
    }

    /// The `m` nearest points, as (squared distance, id) sorted by (distance, id), into `out`.
    pub(crate) fn nearest_n(&self, q: &[f32; D], m: usize, out: &mut Vec<(f32, u32)>) {
        out.clear();
        if m == 0 || self.pts.is_empty() {
            return;
        }
        let mut off = [0f32; D];
        let mut worst = f32::INFINITY;
        self.knn_rec(
            q,
            1,
            0,
            self.pts.len(),
            0,
            0.0,
            &mut off,
            m,
            out,
            &mut worst,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn knn_rec(
        &self,
        q: &[f32; D],
        node: usize,
        lo: usize,
        hi: usize,
        level: u32,
        rd: f32,
        off: &mut [f32; D],
        m: usize,
        out: &mut Vec<(f32, u32)>,
        worst: &mut f32,
    ) {
        if level == self.depth {
            for (p, &id) in self.pts[lo..hi].iter().zip(&self.ids[lo..hi]) {
                let d = dist2(p, q);
                if d <= *worst {
                    insert_sorted(out, (d, id), m);
                    if out.len() == m {
                        *worst = out[m - 1].0;
                    }
                }
            }
            return;
        }
        let dim = self.dims[node] as usize;
        let diff = q[dim] - self.vals[node];
        let mid = lo + (hi - lo) / 2;
        let (near, far, nlo, nhi, flo, fhi) = if diff < 0.0 {
            (2 * node, 2 * node + 1, lo, mid, mid, hi)
        } else {
            (2 * node + 1, 2 * node, mid, hi, lo, mid)
        };
        self.knn_rec(q, near, nlo, nhi, level + 1, rd, off, m, out, worst);
        let old = off[dim];
        let rd_far = rd - old * old + diff * diff;
        if rd_far <= *worst {
            off[dim] = diff;
            self.knn_rec(q, far, flo, fhi, level + 1, rd_far, off, m, out, worst);
            off[dim] = old;
        }
    }

    /// Every point within squared distance `r2` (inclusive), unsorted, appended to `out` as
    /// (squared distance, id).
    pub(crate) fn within(&self, q: &[f32; D], r2: f32, out: &mut Vec<(f32, u32)>) {
        let ids = &self.ids;
        self.visit_within(q, r2, |pos, d| out.push((d, ids[pos])));
    }

    /// Calls `visit(tree-order position, squared distance)` for every point within squared
    /// distance `r2` (inclusive).
    pub(crate) fn visit_within<F: FnMut(usize, f32)>(&self, q: &[f32; D], r2: f32, mut visit: F) {
        if self.pts.is_empty() {
            return;
        }
        let mut off = [0f32; D];
        self.within_rec(q, 1, 0, self.pts.len(), 0, 0.0, &mut off, r2, &mut visit);
    }

    #[allow(clippy::too_many_arguments)]
    fn within_rec<F: FnMut(usize, f32)>(
        &self,
        q: &[f32; D],
        node: usize,
        lo: usize,
        hi: usize,
        level: u32,
        rd: f32,
        off: &mut [f32; D],
        r2: f32,
        out: &mut F,
    ) {
        if level == self.depth {
            for (k, p) in self.pts[lo..hi].iter().enumerate() {
                let d = dist2(p, q);
                if d <= r2 {
                    out(lo + k, d);
                }
            }
            return;
        }
        let dim = self.dims[node] as usize;
        let diff = q[dim] - self.vals[node];
        let mid = lo + (hi - lo) / 2;
        let (near, far, nlo, nhi, flo, fhi) = if diff < 0.0 {
            (2 * node, 2 * node + 1, lo, mid, mid, hi)
        } else {
            (2 * node + 1, 2 * node, mid, hi, lo, mid)
        };
        self.within_rec(q, near, nlo, nhi, level + 1, rd, off, r2, out);
        let old = off[dim];
        let rd_far = rd - old * old + diff * diff;
        if rd_far <= r2 {
            off[dim] = diff;
            self.within_rec(q, far, flo, fhi, level + 1, rd_far, off, r2, out);
            off[dim] = old;
        }
    }
}

#[inline(always)]
pub(crate) fn dist2<const D: usize>(a: &[f32; D], b: &[f32; D]) -> f32 {
    let mut s = 0.0;
    for k in 0..D {
        let t = a[k] - b[k];
        s += t * t;
    }
    s
}

/// What a nearest-point walk keeps: (squared distance, tree-order position) when the caller
/// wants the point, the squared distance alone when it does not. Both are updated only by a
/// strictly nearer point, so both end on the same distance.
trait Best<const D: usize> {
    /// The squared distance to beat.
    fn dist2(&self) -> f32;
    /// Takes the nearest of `pts` (tree-order positions from `first` on) if it beats the best.
    fn scan_leaf(&mut self, pts: &[[f32; D]], first: usize, q: &[f32; D]);
}

impl<const D: usize> Best<D> for (f32, usize) {
    #[inline(always)]
    fn dist2(&self) -> f32 {
        self.0
    }

    #[inline(always)]
    fn scan_leaf(&mut self, pts: &[[f32; D]], first: usize, q: &[f32; D]) {
        for (k, p) in pts.iter().enumerate() {
            let d = dist2(p, q);
            if d < self.0 {
                *self = (d, first + k);
            }
        }
    }
}

impl<const D: usize> Best<D> for f32 {
    #[inline(always)]
    fn dist2(&self) -> f32 {
        *self
    }

    /// A branch-free minimum: no index to carry.
    #[inline(always)]
    fn scan_leaf(&mut self, pts: &[[f32; D]], _first: usize, q: &[f32; D]) {
        *self = pts
            .iter()
            .map(|p| dist2(p, q))
            .fold(*self, |a, d| if d < a { d } else { a });
    }
}

/// Inserts into a list sorted by (distance, id), keeping at most `m` entries.
#[inline]
pub(crate) fn insert_sorted(out: &mut Vec<(f32, u32)>, item: (f32, u32), m: usize) {
    let less = |a: &(f32, u32), b: &(f32, u32)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
    if out.len() == m {
        match out.last() {
            Some(last) if less(&item, last) => {
                out.pop();
            }
            _ => return,
        }
    }
    let mut pos = out.len();
    while pos > 0 && less(&item, &out[pos - 1]) {
        pos -= 1;
    }
    out.insert(pos, item);
}

/// Fills `boxes` for `node` (points `lo..hi`, `levels_left` levels above the leaves) and the
/// nodes below it; returns its box.
fn node_boxes<const D: usize>(
    pts: &[[f32; D]],
    node: usize,
    lo: usize,
    hi: usize,
    levels_left: u32,
    boxes: &mut [([f32; D], [f32; D])],
) -> ([f32; D], [f32; D]) {
    let mut b = ([f32::INFINITY; D], [f32::NEG_INFINITY; D]);
    if levels_left == 0 {
        for p in &pts[lo..hi] {
            for (k, &v) in p.iter().enumerate() {
                b.0[k] = b.0[k].min(v);
                b.1[k] = b.1[k].max(v);
            }
        }
    } else {
        let mid = lo + (hi - lo) / 2;
        let l = node_boxes(pts, 2 * node, lo, mid, levels_left - 1, boxes);
        let r = node_boxes(pts, 2 * node + 1, mid, hi, levels_left - 1, boxes);
        for k in 0..D {
            b.0[k] = l.0[k].min(r.0[k]);
            b.1[k] = l.1[k].max(r.1[k]);
        }
    }
    if let Some(slot) = boxes.get_mut(node) {
        *slot = b;
    }
    b
}

fn build_rec<const D: usize>(
    entries: &mut [(u32, [f32; D])],
    node: usize,
    levels_left: u32,
    splits: &mut Vec<(u32, u8, f32)>,
) {
    if levels_left == 0 || entries.len() < 2 {
        return;
    }
    // Split on the dimension of largest extent.
    let mut lo = [f32::INFINITY; D];
    let mut hi = [f32::NEG_INFINITY; D];
    for (_, p) in entries.iter() {
        for k in 0..D {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut dim = 0;
    for k in 1..D {
        if hi[k] - lo[k] > hi[dim] - lo[dim] {
            dim = k;
        }
    }
    let mid = entries.len() / 2;
    // Deterministic for a given input order (ties are left where the selection puts them).
    entries.select_nth_unstable_by(mid, |a, b| a.1[dim].total_cmp(&b.1[dim]));
    let val = entries[mid].1[dim];
    splits.push((node as u32, dim as u8, val));
    let (left, right) = entries.split_at_mut(mid);
    if left.len() + right.len() >= PAR_MIN {
        let (mut sl, mut sr) = (Vec::new(), Vec::new());
        rayon::join(
            || build_rec(left, 2 * node, levels_left - 1, &mut sl),
            || build_rec(right, 2 * node + 1, levels_left - 1, &mut sr),
        );
        splits.append(&mut sl);
        splits.append(&mut sr);
    } else {
        build_rec(left, 2 * node, levels_left - 1, splits);
        build_rec(right, 2 * node + 1, levels_left - 1, splits);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn brute<const D: usize>(pts: &[[f32; D]], q: &[f32; D], m: usize) -> Vec<(f32, u32)> {
        let mut v: Vec<(f32, u32)> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| (dist2(p, q), i as u32))
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        v.truncate(m);
        v
    }

    #[test]
    fn matches_brute_force() {
        let mut rng = Pcg64::seed_from_u64(1);
        for n in [0usize, 1, 5, 13, 100, 5000] {
            let pts: Vec<[f32; 3]> = (0..n)
                .map(|_| [rng.random(), rng.random(), rng.random::<f32>() * 0.1])
                .collect();
            let tree = KdTree::new(
                pts.iter()
                    .enumerate()
                    .map(|(i, p)| (i as u32, *p))
                    .collect(),
            );
            assert_eq!(tree.points().len(), n);
            let mut out = Vec::new();
            for _ in 0..200 {
                let q = [rng.random(), rng.random(), rng.random()];
                let bf = brute(&pts, &q, 7);
                tree.nearest_n(&q, 7, &mut out);
                assert_eq!(out, bf);
                let one = tree.nearest_one(&q);
                if n > 0 {
                    assert_eq!(one.0, bf[0].0);
                }
                let mut w = Vec::new();
                tree.within(&q, 0.01, &mut w);
                let expected = pts.iter().filter(|p| dist2(p, &q) <= 0.01).count();
                assert_eq!(w.len(), expected);
                let bounded = tree.nearest_within(&q, 0.01);
                match bf.first().filter(|b| b.0 < 0.01) {
                    Some(b) => assert_eq!(bounded.map(|x| x.0), Some(b.0)),
                    None => assert_eq!(bounded, None),
                }
                assert_eq!(tree.nearest_distance_within(&q, 0.01), bounded.map(|x| x.0));
            }
        }
    }

    #[test]
    fn duplicates_are_fine() {
        let pts = vec![[0.5f32; 4]; 100];
        let tree = KdTree::new(
            pts.iter()
                .enumerate()
                .map(|(i, p)| (i as u32, *p))
                .collect(),
        );
        let mut out = Vec::new();
        tree.nearest_n(&[0.5; 4], 5, &mut out);
        assert_eq!(
            out.iter().map(|x| x.1).collect::<Vec<_>>(),
            vec![0, 1, 2, 3, 4]
        );
    }
}
