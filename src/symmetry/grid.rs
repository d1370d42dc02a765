//! A uniform grid over the target samples that answers most nearest-point queries of the symmetry
//! test from the 3 × 3 × 3 cells around the query (crate-internal).
//!
//! A moved probe point that lands near the surface has its nearest target point within one cell
//! of size h; such a query is answered exactly, without a tree walk, whenever the best point in
//! the block is closer than anything outside the block can be. Otherwise the caller falls back to
//! the k-d tree, bounded by the block's best. Entry points: [`NearGrid::nearest_local`] (nearest
//! point) and [`NearGrid::nearest_local_distance`] (its distance alone, for the many queries that
//! need no index).
//!
//! The distance-only query reads a second copy of the points merged by threes along y, so that
//! its block is three runs of memory instead of nine: most queries of the symmetry test find
//! about a dozen points in their block, and the nine row lookups and loop heads had cost more
//! than the distances (−16 % CPU time on seed 7's noisy 60 000-point clouds, −4 to −9 % on
//! T-LESS, its noisy meshes and its noisy 200 000-point clouds). Merging by nines (one run) was
//! no faster: nine copies of the points no longer stay in cache.

use crate::so3::kdtree::dist2;
use std::ops::Range;

/// Target points bucketed by cell (a counting sort), with their original indices.
pub(crate) struct NearGrid {
    origin: [f32; 3],
    h: f32,
    inv_h: f32,
    dims: [usize; 3],
    /// Start of each cell's points in `xs`, `ys`, `zs` and `ids` (`dims` product + 1 entries).
    starts: Vec<u32>,
    /// The points' coordinates in cell order, one array per axis (the distance-only scan of a
    /// block is then packed arithmetic).
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    ids: Vec<u32>,
    /// The same points merged by threes along y: "column" cell (x, y, z) holds the points of
    /// the cells (x, y − 1 … y + 1, z), so a block is three runs of memory instead of nine
    /// (the distance-only queries, where the order of the points does not matter). Start of
    /// each column cell in `column_xyz` (`dims` product + 1 entries).
    column_starts: Vec<u32>,
    /// The column cells' coordinates, one array per axis.
    column_xyz: [Vec<f32>; 3],
    /// Chebyshev distance (in coarse cells of `COARSE` × `COARSE` × `COARSE` cells, saturated at
    /// `MAX_RING`) from each coarse cell to the nearest non-empty one: far from the surface a
    /// query is bounded without looking at any point.
    ring: Vec<u8>,
    coarse_dims: [usize; 3],
}

/// Rings beyond this are not told apart.
const MAX_RING: u8 = 16;
/// Cells per coarse cell along each axis (a coarse map keeps its transform cheap to build).
const COARSE: usize = 4;

/// What the block around a query holds: `B` is (squared distance, index) for
/// [`NearGrid::nearest_local`] and the squared distance for [`NearGrid::nearest_local_distance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Local<B> {
    /// The nearest point of the whole set.
    Exact(B),
    /// Nothing of the whole set is closer than sqrt(`lower2`), and the nearest point is no
    /// farther than sqrt(`upper2`); the block's best, if any.
    Beyond {
        lower2: f32,
        upper2: f32,
        best: Option<B>,
    },
}

/// Grids larger than this many cells get coarser cells instead.
const MAX_CELLS: usize = 1 << 21;

impl NearGrid {
    /// Buckets `points` into cells of about `h` (coarser when the grid would exceed 2²¹ cells).
    pub(crate) fn new(points: &[[f32; 3]], h: f32) -> Self {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if points.is_empty() {
            lo = [0.0; 3];
            hi = [0.0; 3];
        }
        let mut h = if h.is_finite() && h > 0.0 { h } else { 1.0 };
        let dims_for = |h: f32| -> [usize; 3] {
            let mut d = [1usize; 3];
            for k in 0..3 {
                d[k] = ((hi[k] - lo[k]) / h).floor() as usize + 1;
            }
            d
        };
        let mut dims = dims_for(h);
        while dims.iter().product::<usize>() > MAX_CELLS {
            h *= 1.25;
            dims = dims_for(h);
        }
        let inv_h = 1.0 / h;
        let n_cells = dims.iter().product::<usize>();
        let cell_of = |p: &[f32; 3]| -> usize {
            let mut c = [0usize; 3];
            for k in 0..3 {
                c[k] = (((p[k] - lo[k]) * inv_h).floor().max(0.0) as usize).min(dims[k] - 1);
            }
            (c[2] * dims[1] + c[1]) * dims[0] + c[0]
        };
        let mut starts = vec![0u32; n_cells + 1];
        let cells: Vec<usize> = points.iter().map(cell_of).collect();
        for &c in &cells {
            starts[c + 1] += 1;
        }
        for i in 0..n_cells {
            starts[i + 1] += starts[i];
        }
        let mut fill: Vec<u32> = starts[..n_cells].to_vec();
        let mut xyz = [(); 3].map(|()| vec![0f32; points.len()]);
        let mut ids = vec![0u32; points.len()];
        for (i, (&c, p)) in cells.iter().zip(points).enumerate() {
            let slot = fill[c] as usize;
            fill[c] += 1;
            for k in 0..3 {
                xyz[k][slot] = p[k];
            }
            ids[slot] = i as u32;
        }
        let (column_starts, column_xyz) = columns(&starts, &xyz, dims);
        let [xs, ys, zs] = xyz;
        let coarse_dims = dims.map(|d| d.div_ceil(COARSE));
        let mut occupied = vec![false; coarse_dims.iter().product::<usize>()];
        for &i in &cells {
            let (x, y, z) = (
                i % dims[0],
                (i / dims[0]) % dims[1],
                i / (dims[0] * dims[1]),
            );
            occupied[((z / COARSE) * coarse_dims[1] + y / COARSE) * coarse_dims[0] + x / COARSE] =
                true;
        }
        let ring = rings(&occupied, coarse_dims);
        NearGrid {
            origin: lo,
            h,
            inv_h,
            dims,
            starts,
            xs,
            ys,
            zs,
            ids,
            column_starts,
            column_xyz,
            ring,
            coarse_dims,
        }
    }

    /// The nearest point among the 27 cells around `q` (squared distance, index), and whether
    /// it is the nearest overall.
    #[inline]
    pub(crate) fn nearest_local(&self, q: &[f32; 3]) -> Local<(f32, u32)> {
        let (c, safe2) = match self.place(q) {
            Placement::Block { cell, safe2 } => (cell, safe2),
            Placement::Outside { lower2, upper2 } => return Local::outside(lower2, upper2),
        };
        let mut best = (f32::INFINITY, u32::MAX);
        for rows in self.block_rows(c) {
            let ids = &self.ids[rows.clone()];
            let (xs, ys, zs) = (
                &self.xs[rows.clone()],
                &self.ys[rows.clone()],
                &self.zs[rows],
            );
            for (((&x, &y), &z), &id) in xs.iter().zip(ys).zip(zs).zip(ids) {
                let d = dist2(&[x, y, z], q);
                if d < best.0 {
                    best = (d, id);
                }
            }
        }
        Local::from_block(best.0, safe2, (best.1 != u32::MAX).then_some(best))
    }

    /// [`Self::nearest_local`] for the squared distance alone: the same values, found by a
    /// branch-free minimum that the compiler vectorises.
    #[inline]
    pub(crate) fn nearest_local_distance(&self, q: &[f32; 3]) -> Local<f32> {
        let (c, safe2) = match self.place(q) {
            Placement::Block { cell, safe2 } => (cell, safe2),
            Placement::Outside { lower2, upper2 } => return Local::outside(lower2, upper2),
        };
        let [xs, ys, zs] = &self.column_xyz;
        let best = self
            .block_columns(c)
            .map(|run| min_dist2(&xs[run.clone()], &ys[run.clone()], &zs[run], q))
            .fold(f32::INFINITY, f32::min);
        Local::from_block(best, safe2, best.is_finite().then_some(best))
    }

    /// The cell of `q` and how far `q` is from the outside of its 3 × 3 × 3 block, or the bounds
    /// that the coarse rings give when `q` is far from every point. A query off the grid is
    /// placed in the cell nearest to it: every point lies in the grid's box, and no point is
    /// nearer to `q` than to its projection onto the box.
    #[inline]
    fn place(&self, q: &[f32; 3]) -> Placement {
        let mut c = [0usize; 3];
        // Distance from q to the outside of its block, per axis; the block is clipped to the
        // grid, and nothing lies outside the grid.
        let mut safe = f32::INFINITY;
        // Squared distance from q to the grid's box.
        let mut off2 = 0f32;
        for k in 0..3 {
            let t = (q[k] - self.origin[k]) * self.inv_h;
            if t.is_nan() {
                return Placement::Outside {
                    lower2: 0.0,
                    upper2: f32::INFINITY,
                };
            }
            // For t ≥ 0 truncation is the floor (and needs no libm call); it saturates.
            let ck = if t < 0.0 {
                0
            } else {
                (t as usize).min(self.dims[k] - 1)
            };
            let below = self.origin[k] - q[k];
            let above = q[k] - (self.origin[k] + self.dims[k] as f32 * self.h);
            let off = below.max(above).max(0.0);
            off2 += off * off;
            c[k] = ck;
            if ck >= 2 {
                safe = safe.min(q[k] - (self.origin[k] + (ck - 1) as f32 * self.h));
            }
            if ck + 2 < self.dims[k] {
                safe = safe.min((self.origin[k] + (ck + 2) as f32 * self.h) - q[k]);
            }
        }
        // Cell assignment rounds: stay a little inside the geometric bounds.
        let slack = 1e-5 * (1.0 + self.h);
        let cd = &self.coarse_dims;
        let k = self.ring[((c[2] / COARSE) * cd[1] + c[1] / COARSE) * cd[0] + c[0] / COARSE];
        if k >= 2 {
            // Every point lies k − 1 whole coarse cells away along some axis, and some point
            // lies in a coarse cell k away (within (k + 1)·H·√3, H the coarse cell size).
            let big = COARSE as f32 * self.h;
            let lb = ((k - 1) as f32 * big - slack).max(0.0);
            // Bounds from the projection of q onto the box, whose cell this is: the lower one
            // holds for q too, the upper one grows by q's distance from the box.
            let upper2 = if k < MAX_RING {
                ((k + 1) as f32 * big * 3f32.sqrt() + slack + off2.sqrt() * (1.0 + 1e-6)).powi(2)
            } else {
                f32::INFINITY
            };
            return Placement::Outside {
                lower2: (lb * lb).max(off2 * (1.0 - 1e-6)),
                upper2,
            };
        }
        let safe = (safe - slack).max(0.0);
        let safe2 = if safe.is_finite() {
            safe * safe
        } else {
            f32::INFINITY
        };
        Placement::Block { cell: c, safe2 }
    }

    /// The ranges of `xs`/`ys`/`zs` that hold the points of the 3 × 3 × 3 block around `cell`
    /// (one per row of three cells along x, clipped to the grid). All nine rows' bounds are
    /// read before any point: the rows lie in nine cache lines of `starts`, and their loads
    /// then overlap instead of waiting on one another's scans.
    #[inline]
    fn block_rows(&self, cell: [usize; 3]) -> impl Iterator<Item = Range<usize>> {
        let (x0, x1) = self.block_span(cell, 0);
        let (y0, y1) = self.block_span(cell, 1);
        let (z0, z1) = self.block_span(cell, 2);
        let mut rows = [(0u32, 0u32); 9];
        let mut n = 0;
        for z in z0..=z1 {
            for y in y0..=y1 {
                let row = (z * self.dims[1] + y) * self.dims[0];
                rows[n] = (self.starts[row + x0], self.starts[row + x1 + 1]);
                n += 1;
            }
        }
        rows.into_iter()
            .take(n)
            .map(|(a, b)| a as usize..b as usize)
    }

    /// The runs of `column_xyz` that hold the points of the 3 × 3 × 3 block around `cell`: one
    /// per layer along z, each the three column cells along x about the cell's own row.
    #[inline]
    fn block_columns(&self, cell: [usize; 3]) -> impl Iterator<Item = Range<usize>> {
        let (x0, x1) = self.block_span(cell, 0);
        let (z0, z1) = self.block_span(cell, 2);
        let mut runs = [(0u32, 0u32); 3];
        let mut n = 0;
        for z in z0..=z1 {
            let row = (z * self.dims[1] + cell[1]) * self.dims[0];
            runs[n] = (
                self.column_starts[row + x0],
                self.column_starts[row + x1 + 1],
            );
            n += 1;
        }
        runs.into_iter()
            .take(n)
            .map(|(a, b)| a as usize..b as usize)
    }

    /// The first and last cell index of `cell`'s block along axis `k`, clipped to the grid.
    #[inline]
    fn block_span(&self, cell: [usize; 3], k: usize) -> (usize, usize) {
        (
            cell[k].saturating_sub(1),
            (cell[k] + 1).min(self.dims[k] - 1),
        )
    }
}

/// The points (`xyz`, in cell order with cell starts `starts`) merged by threes along y: column
/// cell (x, y, z) gets the points of cells (x, y − 1 … y + 1, z) that exist. Returns the column
/// cells' starts and coordinates.
fn columns(starts: &[u32], xyz: &[Vec<f32>; 3], dims: [usize; 3]) -> (Vec<u32>, [Vec<f32>; 3]) {
    let n_cells = starts.len() - 1;
    let rows_of_y = |y: usize| y.saturating_sub(1)..=(y + 1).min(dims[1] - 1);
    let cell = |x: usize, y: usize, z: usize| (z * dims[1] + y) * dims[0] + x;
    let mut column_starts = vec![0u32; n_cells + 1];
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let count: u32 = rows_of_y(y)
                    .map(|yy| starts[cell(x, yy, z) + 1] - starts[cell(x, yy, z)])
                    .sum();
                column_starts[cell(x, y, z) + 1] = count;
            }
        }
    }
    for i in 0..n_cells {
        column_starts[i + 1] += column_starts[i];
    }
    let total = column_starts[n_cells] as usize;
    let mut column_xyz = [(); 3].map(|()| vec![0f32; total]);
    let mut fill: Vec<u32> = column_starts[..n_cells].to_vec();
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                let c = cell(x, y, z);
                let points = starts[c] as usize..starts[c + 1] as usize;
                for i in points {
                    let p = xyz.each_ref().map(|axis| axis[i]);
                    // The point joins the columns of its own row and of the rows beside it.
                    for yy in rows_of_y(y) {
                        let slot = &mut fill[cell(x, yy, z)];
                        for (axis, &v) in column_xyz.iter_mut().zip(&p) {
                            axis[*slot as usize] = v;
                        }
                        *slot += 1;
                    }
                }
            }
        }
    }
    (column_starts, column_xyz)
}

/// Where a query lies relative to the grid.
enum Placement {
    /// In `cell`, at least sqrt(`safe2`) inside its 3 × 3 × 3 block.
    Block { cell: [usize; 3], safe2: f32 },
    /// Far from every point (or a coordinate not a number): only bounds are known.
    Outside { lower2: f32, upper2: f32 },
}

impl<B: Copy> Local<B> {
    /// The nearest point strictly within squared distance `r2`: this answer where it settles
    /// the question, else `walk` (an exact search bounded by the squared distance it is given,
    /// the lesser of `r2` and the block's bound) or the block's best. `dist2` reads a `B`'s
    /// squared distance.
    #[inline]
    pub(crate) fn within(
        self,
        r2: f32,
        dist2: impl Fn(&B) -> f32,
        walk: impl FnOnce(f32) -> Option<B>,
    ) -> Option<B> {
        match self {
            Local::Exact(b) => (dist2(&b) < r2).then_some(b),
            // Nothing is closer than `lower2`.
            Local::Beyond { lower2, .. } if r2 <= lower2 => None,
            // The nearest point is no farther than `upper2`: that bounds the walk.
            Local::Beyond { upper2, best, .. } => {
                walk(upper2.min(r2)).or(best.filter(|b| dist2(b) < r2))
            }
        }
    }
}

impl<B> Local<B> {
    fn outside(lower2: f32, upper2: f32) -> Self {
        Local::Beyond {
            lower2,
            upper2,
            best: None,
        }
    }

    /// The block's answer: exact when its best (squared distance `best2`) is within the block's
    /// safe distance.
    fn from_block(best2: f32, safe2: f32, best: Option<B>) -> Self {
        match best {
            Some(b) if best2 <= safe2 => Local::Exact(b),
            best => Local::Beyond {
                lower2: safe2,
                upper2: best2,
                best,
            },
        }
    }
}

/// Least squared distance from `q` to the points (`xs[i]`, `ys[i]`, `zs[i]`), ∞ for none. Four
/// running minima, one per lane: the loop has no branch and no index to carry, so it compiles
/// to packed arithmetic; the minimum does not depend on the order it is taken in.
#[inline]
fn min_dist2(xs: &[f32], ys: &[f32], zs: &[f32], q: &[f32; 3]) -> f32 {
    const LANES: usize = 4;
    let (xc, xt) = xs.as_chunks::<LANES>();
    let (yc, yt) = ys.as_chunks::<LANES>();
    let (zc, zt) = zs.as_chunks::<LANES>();
    let mut acc = [f32::INFINITY; LANES];
    for ((x, y), z) in xc.iter().zip(yc).zip(zc) {
        for l in 0..LANES {
            let d = dist2(&[x[l], y[l], z[l]], q);
            acc[l] = if d < acc[l] { d } else { acc[l] };
        }
    }
    let mut best = acc
        .iter()
        .fold(f32::INFINITY, |a, &d| if d < a { d } else { a });
    for ((&x, &y), &z) in xt.iter().zip(yt).zip(zt) {
        let d = dist2(&[x, y, z], q);
        best = if d < best { d } else { best };
    }
    best
}

/// Chebyshev distance transform of the occupied cells (multi-source breadth-first search over
/// the 26-neighbourhood), saturated at [`MAX_RING`].
fn rings(occupied: &[bool], dims: [usize; 3]) -> Vec<u8> {
    let n = dims.iter().product::<usize>();
    let mut ring = vec![MAX_RING; n];
    let mut frontier: Vec<usize> = Vec::new();
    for (i, r) in ring.iter_mut().enumerate() {
        if occupied[i] {
            *r = 0;
            frontier.push(i);
        }
    }
    let mut level = 0u8;
    while !frontier.is_empty() && level + 1 < MAX_RING {
        level += 1;
        let mut next = Vec::new();
        for &i in &frontier {
            let (x, y, z) = (
                i % dims[0],
                (i / dims[0]) % dims[1],
                i / (dims[0] * dims[1]),
            );
            for zz in z.saturating_sub(1)..=(z + 1).min(dims[2] - 1) {
                for yy in y.saturating_sub(1)..=(y + 1).min(dims[1] - 1) {
                    for xx in x.saturating_sub(1)..=(x + 1).min(dims[0] - 1) {
                        let j = (zz * dims[1] + yy) * dims[0] + xx;
                        if ring[j] > level {
                            ring[j] = level;
                            next.push(j);
                        }
                    }
                }
            }
        }
        frontier = next;
    }
    ring
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(pts: &[[f32; 3]], q: &[f32; 3]) -> f32 {
        pts.iter()
            .map(|p| dist2(p, q))
            .fold(f32::INFINITY, f32::min)
    }

    proptest! {
        /// An `Exact` answer is the brute-force nearest; a `Beyond` bound is never violated.
        #[test]
        fn local_answers_are_exact_or_bounds(
            pts in prop::collection::vec(prop::array::uniform3(-1.0f32..1.0), 1..300),
            queries in prop::collection::vec(prop::array::uniform3(-1.3f32..1.3), 1..40),
            h in 0.05f32..0.6,
        ) {
            let grid = NearGrid::new(&pts, h);
            for q in &queries {
                let bf = brute(&pts, q);
                match grid.nearest_local(q) {
                    Local::Exact((d, id)) => {
                        prop_assert_eq!(d, bf);
                        prop_assert_eq!(dist2(&pts[id as usize], q), d);
                    }
                    Local::Beyond { lower2, upper2, best } => {
                        prop_assert!(bf >= lower2);
                        prop_assert!(bf <= upper2);
                        if let Some((d, id)) = best {
                            prop_assert!(d >= bf);
                            prop_assert_eq!(dist2(&pts[id as usize], q), d);
                        }
                    }
                }
            }
        }

        /// The distance-only query is the full query without its indices, bit for bit (the
        /// symmetry test's reports must not depend on which of the two answered).
        #[test]
        fn distance_only_answers_are_the_full_answers_without_indices(
            pts in prop::collection::vec(prop::array::uniform3(-1.0f32..1.0), 1..300),
            queries in prop::collection::vec(prop::array::uniform3(-1.3f32..1.3), 1..40),
            h in 0.05f32..0.6,
        ) {
            let grid = NearGrid::new(&pts, h);
            for q in &queries {
                let without_ids = match grid.nearest_local(q) {
                    Local::Exact((d, _)) => Local::Exact(d),
                    Local::Beyond { lower2, upper2, best } => Local::Beyond {
                        lower2,
                        upper2,
                        best: best.map(|(d, _)| d),
                    },
                };
                prop_assert_eq!(grid.nearest_local_distance(q), without_ids);
            }
        }
    }

    #[test]
    fn points_on_a_plane_are_found_in_the_block() {
        let pts: Vec<[f32; 3]> = (0..400)
            .map(|i| [(i % 20) as f32 * 0.05, (i / 20) as f32 * 0.05, 0.0])
            .collect();
        let grid = NearGrid::new(&pts, 0.1);
        match grid.nearest_local(&[0.51, 0.49, 0.01]) {
            Local::Exact((d, id)) => {
                assert_eq!(d, brute(&pts, &[0.51, 0.49, 0.01]));
                assert_eq!(pts[id as usize], [0.5, 0.5, 0.0]);
            }
            other => panic!("expected an exact answer, got {other:?}"),
        }
    }
}
