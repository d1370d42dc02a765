//! Deterministic near-uniform samplings of SO(3): super-Fibonacci spirals and the Hopf grid.

use std::f64::consts::TAU;

use nalgebra::{Quaternion, UnitQuaternion};
use rayon::prelude::*;

use super::healpix;

/// Super-Fibonacci constant φ = √2 (Alexa, CVPR 2022).
pub const SUPER_FIBONACCI_PHI: f64 = std::f64::consts::SQRT_2;
/// Super-Fibonacci constant ψ = 1.533751168755204288118041…, the real root of ψ⁴ = ψ + 4.
pub const SUPER_FIBONACCI_PSI: f64 = 1.533_751_168_755_204_3;

/// Length of the angle tables: sample i = b·TABLE + j uses the base angle of block b and the
/// offset angle of j.
const TABLE: usize = 1024;

/// `n` super-Fibonacci rotations (Alexa, "Super-Fibonacci Spirals", CVPR 2022).
///
/// For i = 0…n−1: s = i + ½, r = √(s/n), R = √(1 − s/n), α = 2πs/φ, β = 2πs/ψ and
/// q = (r·sin α, r·cos α, R·sin β, R·cos β), with φ = √2 and ψ ≈ 1.5337511687552 (ψ⁴ = ψ + 4).
///
/// **Component order.** The 4-tuple is read as (x, y, z, w), i.e. **w = R·cos β** is the scalar
/// part (the storage order of Eigen's and nalgebra's quaternion coefficients). Any fixed
/// permutation of the coordinates is an isometry of S³, so this choice changes which rotations
/// are produced but not the covering radius or discrepancy. The quaternions are returned as
/// generated (w may be negative; q and −q are the same rotation).
///
/// **Evaluation.** Writing i = b·1024 + j, the angles split as α_i = α(b·1024 + ½) + α(j)
/// (mod 2π), each part reduced exactly as 2π·frac(s/φ). The sines and cosines of the 1024
/// offsets and of the ⌈n/1024⌉ block bases are tabulated once, and every sample is one complex
/// product per angle (error ≈ 2 ulp, no per-sample trigonometry). Samples are independent, so
/// the rayon split cannot change the output: it is deterministic.
///
/// # Examples
///
/// ```
/// use approx::assert_relative_eq;
/// use gpsym::so3::super_fibonacci;
///
/// let q = super_fibonacci(1000);
/// assert_eq!(q.len(), 1000);
/// assert_relative_eq!(q[0].quaternion().norm(), 1.0, epsilon = 1e-12);
/// ```
pub fn super_fibonacci(n: usize) -> Vec<UnitQuaternion<f64>> {
    let inv_n = 1.0 / n as f64;
    let inv_phi = 1.0 / SUPER_FIBONACCI_PHI;
    let inv_psi = 1.0 / SUPER_FIBONACCI_PSI;
    // (sin, cos) of 2π·frac(x).
    let turn = |x: f64| (TAU * x.fract()).sin_cos();
    let offsets: Vec<[(f64, f64); 2]> = (0..TABLE.min(n))
        .map(|j| [turn(j as f64 * inv_phi), turn(j as f64 * inv_psi)])
        .collect();
    let bases: Vec<[(f64, f64); 2]> = (0..n.div_ceil(TABLE))
        .into_par_iter()
        .map(|b| {
            let s0 = (b * TABLE) as f64 + 0.5;
            [turn(s0 * inv_phi), turn(s0 * inv_psi)]
        })
        .collect();
    (0..n)
        .into_par_iter()
        .with_min_len(TABLE)
        .map(|i| {
            let ([(sa0, ca0), (sb0, cb0)], [(sa1, ca1), (sb1, cb1)]) =
                (bases[i / TABLE], offsets[i % TABLE]);
            // sin/cos of a sum.
            let (sa, ca) = (sa0 * ca1 + ca0 * sa1, ca0 * ca1 - sa0 * sa1);
            let (sb, cb) = (sb0 * cb1 + cb0 * sb1, cb0 * cb1 - sb0 * sb1);
            let t = (i as f64 + 0.5) * inv_n;
            let r = t.sqrt();
            let big_r = (1.0 - t).max(0.0).sqrt();
            UnitQuaternion::new_unchecked(Quaternion::new(big_r * cb, r * sa, r * ca, big_r * sb))
        })
        .collect()
}

/// Number of rotations of the Hopf grid at `level`: 72·8^level.
pub fn hopf_grid_len(level: u32) -> usize {
    72usize << (3 * level as usize)
}

/// The incremental Hopf-fibration grid of Yershova, Jain, LaValle & Mitchell (IJRR 2010).
///
/// SO(3) is parameterised by Hopf coordinates (θ, φ) ∈ S² and ψ ∈ S¹:
/// q = (w, x, y, z) = (cos(θ/2)·cos(ψ/2), cos(θ/2)·sin(ψ/2), sin(θ/2)·cos(φ + ψ/2),
/// sin(θ/2)·sin(φ + ψ/2)), with ψ ∈ [0, 2π) covering SO(3) once (ψ + 2π gives −q).
/// At `level` L the S² factor is the set of HEALPix pixel centres at nside = 2^L
/// (12·4^L cells) and the S¹ factor the 6·2^L mid-points ψ_j = (j + ½)·2π/(6·2^L),
/// giving **72·8^L** rotations (72, 576, 4 608, 36 864, 294 912, 2 359 296, …).
///
/// Order: index = p·(6·2^L) + j with p the HEALPix **nested** pixel index, so the grid is
/// hierarchical: the 8 children of (p, j) at level L+1 are (4p + a, 2j + b), a ∈ 0..4, b ∈ 0..2,
/// and their Hopf-coordinate cells tile the parent's cell (cells near θ = π are sheared, so a
/// child centre can be farther from its parent centre than the covering radius).
///
/// Measured covering radius (see [`covering_radius_deg`](super::covering_radius_deg)): about
/// 1.35× the lower bound at every level (27.9° at L = 1, 13.9° at L = 2, 6.95° at L = 3).
///
/// # Examples
///
/// ```
/// use gpsym::so3::hopf_grid;
///
/// assert_eq!(hopf_grid(0).len(), 72);
/// assert_eq!(hopf_grid(1).len(), 576);
/// ```
pub fn hopf_grid(level: u32) -> Vec<UnitQuaternion<f64>> {
    let nside = 1u64 << level;
    let n_psi = 6usize << level;
    let n_pix = healpix::n_pixels(nside) as usize;
    let psi_half: Vec<(f64, f64)> = (0..n_psi)
        .map(|j| (0.5 * TAU * (j as f64 + 0.5) / n_psi as f64).sin_cos())
        .collect();
    let mut out = vec![UnitQuaternion::identity(); n_pix * n_psi];
    out.par_chunks_mut(n_psi).enumerate().for_each(|(p, row)| {
        let (z, phi) = healpix::pix2zphi_nest(nside, p as u64);
        let cos_half_theta = (0.5 * (1.0 + z)).max(0.0).sqrt();
        let sin_half_theta = (0.5 * (1.0 - z)).max(0.0).sqrt();
        let (sin_phi, cos_phi) = phi.sin_cos();
        for (slot, &(sin_hp, cos_hp)) in row.iter_mut().zip(&psi_half) {
            // cos(φ + ψ/2) and sin(φ + ψ/2) by the addition theorems.
            let c = cos_phi * cos_hp - sin_phi * sin_hp;
            let s = sin_phi * cos_hp + cos_phi * sin_hp;
            *slot = UnitQuaternion::new_normalize(Quaternion::new(
                cos_half_theta * cos_hp,
                cos_half_theta * sin_hp,
                sin_half_theta * c,
                sin_half_theta * s,
            ));
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::{covering_radius_deg, covering_radius_lower_bound_deg, geodesic_angle};
    use approx::assert_relative_eq;

    #[test]
    fn psi_constant_is_the_root() {
        let p = SUPER_FIBONACCI_PSI;
        assert_relative_eq!(p.powi(4), p + 4.0, epsilon = 1e-13);
    }

    #[test]
    fn super_fibonacci_unit_norm_and_deterministic() {
        let a = super_fibonacci(10_000);
        assert_eq!(a.len(), 10_000);
        for q in &a {
            assert!((q.quaternion().norm() - 1.0).abs() < 1e-12);
        }
        let b = super_fibonacci(10_000);
        assert_eq!(a, b);
        assert!(super_fibonacci(0).is_empty());
        assert_eq!(super_fibonacci(1).len(), 1);
    }

    #[test]
    fn super_fibonacci_matches_formula() {
        let n = 37;
        let q = super_fibonacci(n);
        for (i, qi) in q.iter().enumerate() {
            let s = i as f64 + 0.5;
            let r = (s / n as f64).sqrt();
            let big_r = (1.0 - s / n as f64).sqrt();
            let a = TAU * s / SUPER_FIBONACCI_PHI;
            let b = TAU * s / SUPER_FIBONACCI_PSI;
            let c = &qi.quaternion().coords; // (x, y, z, w)
            assert_relative_eq!(c[0], r * a.sin(), epsilon = 1e-12);
            assert_relative_eq!(c[1], r * a.cos(), epsilon = 1e-12);
            assert_relative_eq!(c[2], big_r * b.sin(), epsilon = 1e-12);
            assert_relative_eq!(c[3], big_r * b.cos(), epsilon = 1e-12);
        }
    }

    #[test]
    fn super_fibonacci_large_n_is_accurate() {
        // The tabulated angle sums against direct evaluation (with exact reduction) at 2²⁰.
        let n = 1usize << 20;
        let q = super_fibonacci(n);
        let turn = |x: f64| (TAU * x.fract()).sin_cos();
        for i in [0usize, 1, 1023, 1024, 1025, 500_000, 777_777, n - 1] {
            let s = i as f64 + 0.5;
            let (sa, ca) = turn(s / SUPER_FIBONACCI_PHI);
            let (sb, cb) = turn(s / SUPER_FIBONACCI_PSI);
            let r = (s / n as f64).sqrt();
            let big_r = (1.0 - s / n as f64).sqrt();
            let c = &q[i].quaternion().coords;
            for (got, want) in [
                (c[0], r * sa),
                (c[1], r * ca),
                (c[2], big_r * sb),
                (c[3], big_r * cb),
            ] {
                assert!((got - want).abs() < 1e-9, "i {i}: {got} vs {want}");
            }
            assert!((c.norm() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn super_fibonacci_covering_4096() {
        // Reference doc §7.2: 14.07° at N = 4096, 1.31× the bound of 10.75°.
        let q = super_fibonacci(4096);
        let cov = covering_radius_deg(&q, 50_000, 1);
        let bound = covering_radius_lower_bound_deg(4096);
        eprintln!("super-Fibonacci 4096: covering {cov:.3} bound {bound:.3}");
        assert!((10.7..10.8).contains(&bound), "bound {bound}");
        assert!(cov > 12.5 && cov < 15.0, "covering {cov}");
        assert!(cov / bound < 1.6, "ratio {}", cov / bound);
    }

    #[test]
    fn hopf_counts_and_norms() {
        for level in 0..4 {
            let g = hopf_grid(level);
            assert_eq!(g.len(), 72 * 8usize.pow(level));
            assert_eq!(g.len(), hopf_grid_len(level));
            for q in &g {
                assert!((q.quaternion().norm() - 1.0).abs() < 1e-12);
            }
        }
        assert_eq!(hopf_grid(2).len(), 4608);
    }

    #[test]
    fn hopf_has_no_duplicate_rotations() {
        let g = hopf_grid(1);
        let mut min = f64::INFINITY;
        for i in 0..g.len() {
            for j in 0..i {
                min = min.min(geodesic_angle(&g[i], &g[j]));
            }
        }
        // 576 rotations: spacing well above zero (covering radius ≈ 30°).
        assert!(min > 0.1, "min separation {min}");
    }

    #[test]
    fn hopf_is_hierarchical() {
        let g1 = hopf_grid(1);
        let g2 = hopf_grid(2);
        let (m1, m2) = (12usize, 24usize);
        let mut worst = 0.0f64;
        let mut sum = 0.0f64;
        for p in 0..48usize {
            for j in 0..m1 {
                let parent = g1[p * m1 + j];
                for a in 0..4 {
                    for b in 0..2 {
                        let child = g2[(4 * p + a) * m2 + 2 * j + b];
                        let d = geodesic_angle(&parent, &child).to_degrees();
                        worst = worst.max(d);
                        sum += d;
                    }
                }
            }
        }
        // Children lie in the parent's Hopf-coordinate cell. Those cells are products
        // (HEALPix cell × ψ-interval) and are sheared near θ = π, where φ acts as a fibre
        // phase, so the farthest child is ≈ 51° from its parent while the mean is ≈ 16°
        // (the level-1 covering radius is ≈ 28°).
        let mean = sum / 4608.0;
        assert!(mean < 20.0, "mean parent-child distance {mean}");
        assert!(worst < 60.0, "worst parent-child distance {worst}");
    }

    #[test]
    fn hopf_covering_radius() {
        // Reference doc §7.2: Hopf ≈ 1.40–1.66× the bound.
        for level in [1u32, 2, 3] {
            let g = hopf_grid(level);
            let cov = covering_radius_deg(&g, 50_000, 7);
            let bound = covering_radius_lower_bound_deg(g.len());
            let ratio = cov / bound;
            eprintln!(
                "hopf level {level}: n {} covering {cov:.3} bound {bound:.3} ratio {ratio:.3}",
                g.len()
            );
            assert!(
                ratio > 1.15 && ratio < 1.75,
                "level {level}: {cov}° vs {bound}°"
            );
        }
    }
}
