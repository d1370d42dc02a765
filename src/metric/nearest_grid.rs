//! Exact nearest-point distances for queries confined to a ball, by a voxel grid of candidate
//! lists (the inner loop of [`adds_batch`](super::adds_batch)).
//!
//! Queries of a batched ADD-S are rotated, centred model points, so they all lie in the ball
//! ‖u‖ ≤ r_max. The cube around that ball is cut into G³ cells. For a cell with centre m and
//! half-diagonal h, every query x in the cell has d(x) ≤ d(m) + h =: U (d is 1-Lipschitz), so
//! its nearest point p satisfies dist(p, cell) ≤ U: the cell stores exactly those points.
//! A query is then a cell lookup plus a short linear scan, independent of how far the query
//! lies from the surface (far queries are what make k-d trees slow here).

use rayon::prelude::*;

use crate::so3::kdtree::KdTree;

/// Relative slack on the candidate bound (covers f32 rounding of the build).
const SLACK: f32 = 1e-4;

pub(crate) struct NearestGrid {
    g: usize,
    lo: f32,
    inv_cell: f32,
    /// CSR offsets into `blocks`, one entry per cell plus one.
    offsets: Vec<u32>,
    /// The candidates of every cell in blocks of 4, structure-of-arrays ([x; 4], [y; 4], [z; 4]),
    /// padded with +∞ coordinates (which never win the minimum).
    blocks: Vec<[[f32; 4]; 3]>,
    /// Fallback for queries outside the grid (only through rounding).
    tree: KdTree<3>,
}

impl NearestGrid {
    /// Grid side for `n` points: about 1.25·√n cells per axis, between 8 and 64.
    pub(crate) fn side_for(n: usize) -> usize {
        ((1.25 * (n as f64).sqrt()).ceil() as usize).clamp(8, 64)
    }

    /// Builds the grid over `points` (already centred), for queries with ‖u‖ ≤ `r_max`.
    pub(crate) fn new(points: &[[f32; 3]], r_max: f32, g: usize) -> Self {
        let tree = KdTree::new(
            points
                .iter()
                .enumerate()
                .map(|(i, p)| (i as u32, *p))
                .collect(),
        );
        let g = g.max(1);
        let half = r_max.max(1e-30) * (1.0 + SLACK) + 1e-30;
        let lo = -half;
        let cell = 2.0 * half / g as f32;
        let h = 0.5 * cell * 3f32.sqrt();
        let cells: Vec<Vec<u32>> = (0..g * g * g)
            .into_par_iter()
            .with_min_len(64)
            .map(|idx| {
                let (i, j, k) = (idx / (g * g), (idx / g) % g, idx % g);
                let c0 = [
                    lo + i as f32 * cell,
                    lo + j as f32 * cell,
                    lo + k as f32 * cell,
                ];
                let m = [c0[0] + 0.5 * cell, c0[1] + 0.5 * cell, c0[2] + 0.5 * cell];
                // Cells that cannot contain a query stay empty.
                let m_norm = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
                if m_norm - h > half {
                    return Vec::new();
                }
                let (d2, _) = tree.nearest_one(&m);
                let u_bound = (d2.max(0.0).sqrt() + h) * (1.0 + SLACK) + 1e-30;
                let reach = u_bound + h;
                let mut out = Vec::new();
                tree.visit_within(&m, reach * reach, |pos, _| {
                    let Some(p) = tree.points().get(pos) else {
                        return;
                    };
                    // Squared distance from p to the cell (a box).
                    let mut b2 = 0f32;
                    for a in 0..3 {
                        let t = (c0[a] - p[a]).max(p[a] - (c0[a] + cell)).max(0.0);
                        b2 += t * t;
                    }
                    if b2 <= u_bound * u_bound {
                        out.push(tree.ids().get(pos).copied().unwrap_or(0));
                    }
                });
                out.sort_unstable();
                out
            })
            .collect();
        let mut offsets = Vec::with_capacity(cells.len() + 1);
        let total: usize = cells.iter().map(Vec::len).sum();
        let mut blocks = Vec::with_capacity(total / 4 + cells.len());
        offsets.push(0u32);
        for c in &cells {
            for chunk in c.chunks(4) {
                let mut b = [[f32::INFINITY; 4]; 3];
                for (l, &i) in chunk.iter().enumerate() {
                    if let Some(p) = points.get(i as usize) {
                        for a in 0..3 {
                            b[a][l] = p[a];
                        }
                    }
                }
                blocks.push(b);
            }
            offsets.push(blocks.len() as u32);
        }
        NearestGrid {
            g,
            lo,
            inv_cell: 1.0 / cell,
            offsets,
            blocks,
            tree,
        }
    }

    /// Squared distance from `q` to the nearest point.
    #[inline]
    pub(crate) fn nearest_d2(&self, q: &[f32; 3]) -> f32 {
        let fi = (q[0] - self.lo) * self.inv_cell;
        let fj = (q[1] - self.lo) * self.inv_cell;
        let fk = (q[2] - self.lo) * self.inv_cell;
        let gf = self.g as f32;
        if !(fi >= 0.0 && fj >= 0.0 && fk >= 0.0 && fi < gf && fj < gf && fk < gf) {
            return self.tree.nearest_one(q).0;
        }
        // In range (checked above), so the cheap f32 → i32 conversion is exact.
        let (i, j, k) = (fi as i32 as usize, fj as i32 as usize, fk as i32 as usize);
        let idx = (i * self.g + j) * self.g + k;
        let (Some(&a), Some(&b)) = (self.offsets.get(idx), self.offsets.get(idx + 1)) else {
            return self.tree.nearest_one(q).0;
        };
        let (a, b) = (a as usize, b as usize);
        if a == b {
            return self.tree.nearest_one(q).0;
        }
        let Some(blocks) = self.blocks.get(a..b) else {
            return self.tree.nearest_one(q).0;
        };
        let mut best = [f32::INFINITY; 4];
        for blk in blocks {
            for l in 0..4 {
                let dx = blk[0][l] - q[0];
                let dy = blk[1][l] - q[1];
                let dz = blk[2][l] - q[2];
                let d = dx * dx + dy * dy + dz * dz;
                best[l] = if d < best[l] { d } else { best[l] };
            }
        }
        best[0].min(best[1]).min(best[2].min(best[3]))
    }

    /// Mean candidate-list length (padded) over non-empty cells (diagnostics).
    #[cfg(test)]
    pub(crate) fn mean_list_len(&self) -> f64 {
        let lens: Vec<u32> = self
            .offsets
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|l| *l > 0)
            .collect();
        4.0 * lens.iter().map(|&l| l as f64).sum::<f64>() / lens.len().max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    #[test]
    fn matches_brute_force_inside_the_ball() {
        let mut rng = Pcg64::seed_from_u64(5);
        let pts: Vec<[f32; 3]> = (0..800)
            .map(|i| {
                let a = i as f32 * 2.4;
                [0.3 * a.cos(), 0.3 * a.sin(), rng.random_range(-0.4..0.4)]
            })
            .collect();
        let r_max = pts
            .iter()
            .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
            .fold(0f32, f32::max);
        let grid = NearestGrid::new(&pts, r_max, NearestGrid::side_for(pts.len()));
        assert!(grid.mean_list_len() > 0.0);
        for _ in 0..20_000 {
            // Random query in the ball.
            let q = loop {
                let q = [
                    rng.random_range(-r_max..r_max),
                    rng.random_range(-r_max..r_max),
                    rng.random_range(-r_max..r_max),
                ];
                if q[0] * q[0] + q[1] * q[1] + q[2] * q[2] <= r_max * r_max {
                    break q;
                }
            };
            let brute = pts
                .iter()
                .map(|p| {
                    let (dx, dy, dz) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
                    dx * dx + dy * dy + dz * dz
                })
                .fold(f32::INFINITY, f32::min);
            assert_eq!(grid.nearest_d2(&q), brute);
        }
        // Outside the grid: the tree answers.
        let far = [10.0, 0.0, 0.0];
        assert!(grid.nearest_d2(&far) > 90.0);
    }
}
