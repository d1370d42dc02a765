//! Covering radius (dispersion) of a rotation set, and its theoretical lower bound.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;

use super::qtree::QuatTree;

/// Thickness of the thinnest covering of R³ used for the bound (reference doc §7.2: "about 1.43").
pub const COVERING_THICKNESS_R3: f64 = 1.43;

/// At least this many of the worst random probes are refined by local search…
const N_REFINED_MIN: usize = 64;
/// …and one probe in this many.
const REFINED_PER: usize = 100;

/// A uniformly distributed random rotation (Shoemake's method).
pub(crate) fn random_rotation<R: Rng + ?Sized>(rng: &mut R) -> UnitQuaternion<f64> {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random::<f64>() * std::f64::consts::TAU;
    let u3: f64 = rng.random::<f64>() * std::f64::consts::TAU;
    let a = (1.0 - u1).sqrt();
    let b = u1.sqrt();
    UnitQuaternion::new_normalize(Quaternion::new(
        b * u3.cos(),
        a * u2.sin(),
        a * u2.cos(),
        b * u3.sin(),
    ))
}

/// A uniformly distributed random unit vector in R³.
fn random_unit3<R: Rng + ?Sized>(rng: &mut R) -> Vector3<f64> {
    let z: f64 = 2.0 * rng.random::<f64>() - 1.0;
    let phi: f64 = rng.random::<f64>() * std::f64::consts::TAU;
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(s * phi.cos(), s * phi.sin(), z)
}

/// Estimated covering radius (degrees, rotation angle) of `samples`:
/// max over rotations R of min over samples S of the geodesic angle θ(R, S).
///
/// Method: `n_probe` uniformly random probe rotations (Pcg64 seeded with `seed`) are looked up
/// in a k-d tree over the samples in R⁴ (samples stored with w ≥ 0, each probe queried as q and
/// −q, so q ≡ −q). The worst probes (max(64, n_probe/100) of them) are then refined by a local
/// pattern search (random directions, shrinking step, down to 0.1 % of the distance) that
/// maximises the nearest-sample distance, i.e. climbs to a Voronoi vertex. The result is a
/// **lower estimate** of the true covering radius that converges to it from below; with
/// 10⁴–10⁵ probes it is typically within a few per cent (13.9° against Alexa's 14.07° for
/// 4 096 super-Fibonacci rotations). Deterministic for a given `seed`. Returns 180° for an
/// empty set and 0 when `n_probe` is 0.
///
/// # Examples
///
/// ```
/// use gpsym::so3::{covering_radius_deg, covering_radius_lower_bound_deg, super_fibonacci};
///
/// let q = super_fibonacci(4096);
/// let cov = covering_radius_deg(&q, 20_000, 0);
/// let bound = covering_radius_lower_bound_deg(4096);
/// assert!(cov > bound && cov < 1.6 * bound); // ≈ 14° against 10.75°
/// ```
pub fn covering_radius_deg(samples: &[UnitQuaternion<f64>], n_probe: usize, seed: u64) -> f64 {
    let tree = QuatTree::new(samples);
    if tree.is_empty() {
        return 180.0;
    }
    if n_probe == 0 {
        return 0.0;
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let probes: Vec<UnitQuaternion<f64>> =
        (0..n_probe).map(|_| random_rotation(&mut rng)).collect();
    let dist: Vec<f64> = probes.par_iter().map(|q| tree.nearest(q).0).collect();

    // Indices of the worst probes (largest distance), ties by index.
    let mut order: Vec<usize> = (0..n_probe).collect();
    order.sort_by(|&a, &b| dist[b].total_cmp(&dist[a]).then(a.cmp(&b)));
    order.truncate(N_REFINED_MIN.max(n_probe / REFINED_PER));

    let refined = order
        .par_iter()
        .map(|&i| {
            let mut local =
                Pcg64::seed_from_u64(seed ^ (0x9E37_79B9_7F4A_7C15u64.wrapping_mul(i as u64 + 1)));
            refine_probe(&tree, probes[i], dist[i], &mut local)
        })
        .reduce(|| 0.0, f64::max);
    let best_random = dist.iter().copied().fold(0.0, f64::max);
    best_random.max(refined).to_degrees()
}

/// Local pattern search maximising the nearest-sample distance from `start`.
fn refine_probe(tree: &QuatTree, start: UnitQuaternion<f64>, d0: f64, rng: &mut Pcg64) -> f64 {
    let mut q = start;
    let mut d = d0;
    let mut step = 0.25 * d0.max(1e-6);
    let min_step = 1e-3 * d0.max(1e-6);
    let mut rounds = 0;
    while step > min_step && rounds < 100 {
        rounds += 1;
        let mut best = (d, q);
        for _ in 0..8 {
            let axis = random_unit3(rng);
            let cand = UnitQuaternion::from_scaled_axis(axis * step) * q;
            let dc = tree.nearest(&cand).0;
            if dc > best.0 {
                best = (dc, cand);
            }
        }
        if best.0 > d {
            d = best.0;
            q = best.1;
        } else {
            step *= 0.5;
        }
    }
    d
}

/// Lower bound (degrees) on the covering radius of any set of `n` rotations.
///
/// A geodesic ball of rotation-angle radius θ takes up the fraction (θ − sin θ)/π of SO(3), and
/// no covering of R³ is thinner than about 1.43 ([`COVERING_THICKNESS_R3`]), so a covering by n
/// balls needs n·(θ − sin θ)/π ≥ 1.43. This function **solves that relation numerically**
/// (bisection on θ ∈ [0, π]) for θ_min: (θ − sin θ) = 1.43·π/n. For large n it approaches the
/// asymptotic form θ_min ≈ (6π·1.43/n)^{1/3} ≈ 172°·n^{−1/3} (reference doc §7.2; e.g. 41.6° at
/// n = 72, 10.75° at 4096, 1.69° at 2²⁰). Returns 180° for n ≤ 1.
pub fn covering_radius_lower_bound_deg(n: usize) -> f64 {
    let target = COVERING_THICKNESS_R3 * std::f64::consts::PI / n as f64;
    if n == 0 || target >= std::f64::consts::PI {
        return 180.0;
    }
    let f = |t: f64| {
        if t < 1e-2 {
            let t2 = t * t;
            t * t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0))
        } else {
            t - t.sin()
        }
    };
    let (mut lo, mut hi) = (0.0f64, std::f64::consts::PI);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    (0.5 * (lo + hi)).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn bound_matches_reference_table() {
        // Reference doc §7.2 table.
        for (n, deg) in [
            (72usize, 41.6),
            (4608, 10.3),
            (100_000, 3.7),
            (1 << 20, 1.69),
            (2_359_296, 1.29),
            (10_000_000, 0.80),
        ] {
            let b = covering_radius_lower_bound_deg(n);
            assert!(
                (b - deg).abs() < 0.051 * deg.max(1.0),
                "n {n}: {b} vs {deg}"
            );
        }
        // Asymptotic form.
        let n = 1e9;
        let asym = (6.0 * std::f64::consts::PI * 1.43 / n).cbrt().to_degrees();
        assert_relative_eq!(
            covering_radius_lower_bound_deg(n as usize),
            asym,
            max_relative = 1e-6
        );
        assert_eq!(covering_radius_lower_bound_deg(1), 180.0);
    }

    #[test]
    fn random_rotations_are_unit() {
        let mut rng = Pcg64::seed_from_u64(3);
        for _ in 0..100 {
            let q = random_rotation(&mut rng);
            assert!((q.quaternion().norm() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn covering_of_identity_is_pi_over_two_ish() {
        // One sample at the identity: the farthest rotation is a half-turn, 180°.
        let c = covering_radius_deg(&[UnitQuaternion::identity()], 2000, 5);
        assert!(c > 170.0 && c <= 180.0 + 1e-9, "{c}");
    }

    #[test]
    fn covering_is_deterministic_and_sign_blind() {
        let q = crate::so3::super_fibonacci(512);
        let flipped: Vec<_> = q
            .iter()
            .enumerate()
            .map(|(i, x)| {
                if i % 2 == 0 {
                    UnitQuaternion::new_unchecked(-x.into_inner())
                } else {
                    *x
                }
            })
            .collect();
        let a = covering_radius_deg(&q, 5000, 11);
        let b = covering_radius_deg(&q, 5000, 11);
        let c = covering_radius_deg(&flipped, 5000, 11);
        assert_eq!(a, b);
        assert_relative_eq!(a, c, epsilon = 1e-9);
    }

    #[test]
    fn random_sets_are_worse_than_super_fibonacci() {
        let mut rng = Pcg64::seed_from_u64(9);
        let rand_set: Vec<_> = (0..4096).map(|_| random_rotation(&mut rng)).collect();
        let cr = covering_radius_deg(&rand_set, 30_000, 2);
        let cs = covering_radius_deg(&crate::so3::super_fibonacci(4096), 30_000, 2);
        assert!(cr > 1.3 * cs, "random {cr} vs super-Fibonacci {cs}");
    }
}
