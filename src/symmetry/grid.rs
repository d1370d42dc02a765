//! A uniform grid over the target samples that answers most nearest-point queries of the symmetry
//! test from the 3 × 3 × 3 cells around the query (crate-internal).
//!
//! A moved probe point that lands near the surface has its nearest target point within one cell
//! of size h; such a query is answered exactly, without a tree walk, whenever the best point in
//! the block is closer than anything outside the block can be. Otherwise the caller falls back to
//! the k-d tree, bounded by the block's best. [`NearGrid::nearest_local`] is the entry point.

/// Target points bucketed by cell (a counting sort), with their original indices.
pub(crate) struct NearGrid {
    origin: [f32; 3],
    h: f32,
    inv_h: f32,
    dims: [usize; 3],
    /// Start of each cell's points in `pts` (`dims` product + 1 entries).
    starts: Vec<u32>,
    pts: Vec<[f32; 3]>,
    ids: Vec<u32>,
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

/// What the block around a query holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Local {
    /// The nearest point of the whole set (squared distance, index).
    Exact(f32, u32),
    /// Nothing of the whole set is closer than sqrt of the first squared distance, and the
    /// nearest point is no farther than sqrt of the second; the block's best (squared distance,
    /// index), if any.
    Beyond(f32, f32, Option<(f32, u32)>),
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
        let mut pts = vec![[0f32; 3]; points.len()];
        let mut ids = vec![0u32; points.len()];
        for (i, (&c, p)) in cells.iter().zip(points).enumerate() {
            let slot = fill[c] as usize;
            fill[c] += 1;
            pts[slot] = *p;
            ids[slot] = i as u32;
        }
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
            pts,
            ids,
            ring,
            coarse_dims,
        }
    }

    /// The nearest point among the 27 cells around `q`, and whether it is the nearest overall.
    #[inline]
    pub(crate) fn nearest_local(&self, q: &[f32; 3]) -> Local {
        let mut c = [0usize; 3];
        // Distance from q to the outside of its block, per axis; the block is clipped to the
        // grid, and nothing lies outside the grid.
        let mut safe = f32::INFINITY;
        for k in 0..3 {
            let t = (q[k] - self.origin[k]) * self.inv_h;
            // For t ≥ 0 truncation is the floor (and needs no libm call).
            if !(t >= 0.0 && (t as usize) < self.dims[k]) {
                return Local::Beyond(0.0, f32::INFINITY, None);
            }
            let ck = t as usize;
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
            let ub = if k < MAX_RING {
                ((k + 1) as f32 * big * 3f32.sqrt() + slack).powi(2)
            } else {
                f32::INFINITY
            };
            return Local::Beyond(lb * lb, ub, None);
        }
        let safe = (safe - slack).max(0.0);
        let safe2 = if safe.is_finite() {
            safe * safe
        } else {
            f32::INFINITY
        };
        let mut best = (f32::INFINITY, u32::MAX);
        let (x0, x1) = (c[0].saturating_sub(1), (c[0] + 1).min(self.dims[0] - 1));
        let (y0, y1) = (c[1].saturating_sub(1), (c[1] + 1).min(self.dims[1] - 1));
        let (z0, z1) = (c[2].saturating_sub(1), (c[2] + 1).min(self.dims[2] - 1));
        for z in z0..=z1 {
            for y in y0..=y1 {
                let row = (z * self.dims[1] + y) * self.dims[0];
                let (a, b) = (
                    self.starts[row + x0] as usize,
                    self.starts[row + x1 + 1] as usize,
                );
                for (p, &id) in self.pts[a..b].iter().zip(&self.ids[a..b]) {
                    let d = crate::so3::kdtree::dist2(p, q);
                    if d < best.0 {
                        best = (d, id);
                    }
                }
            }
        }
        if best.0 <= safe2 {
            Local::Exact(best.0, best.1)
        } else {
            Local::Beyond(safe2, best.0, (best.1 != u32::MAX).then_some(best))
        }
    }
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
    use crate::so3::kdtree::dist2;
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
                    Local::Exact(d, id) => {
                        prop_assert_eq!(d, bf);
                        prop_assert_eq!(dist2(&pts[id as usize], q), d);
                    }
                    Local::Beyond(bound, upper, best) => {
                        prop_assert!(bf >= bound);
                        prop_assert!(bf <= upper);
                        if let Some((d, id)) = best {
                            prop_assert!(d >= bf);
                            prop_assert_eq!(dist2(&pts[id as usize], q), d);
                        }
                    }
                }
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
            Local::Exact(d, id) => {
                assert_eq!(d, brute(&pts, &[0.51, 0.49, 0.01]));
                assert_eq!(pts[id as usize], [0.5, 0.5, 0.0]);
            }
            other => panic!("expected an exact answer, got {other:?}"),
        }
    }
}
