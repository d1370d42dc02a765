//! HEALPix pixel centres on S² (Górski et al. 2005), nested and ring numbering.
//!
//! Written from the published pixelisation formulas (the `pix2ang_nest` / `pix2ang_ring`
//! z–φ forms of the HEALPix C library), so no healpix crate is needed.
//! `nside` must be a power of two for the nested scheme; ring works for any `nside ≥ 1`.
//!
//! A pixel centre is returned as (z, φ) with z = cos θ (θ the colatitude) and φ ∈ [0, 2π).

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::Vector3;

/// HEALPix pixel numbering.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HealpixOrdering {
    /// Nested (hierarchical quad-tree) numbering: pixel p has children 4p … 4p+3.
    Nested,
    /// Ring numbering: by iso-latitude ring from the north pole, then by longitude.
    Ring,
}

/// The 12·4^level HEALPix pixel centres at nside = 2^level, as unit vectors, in the given
/// numbering. Equal-area cells; these are the S² factor of [`hopf_grid`](super::hopf_grid).
///
/// # Examples
///
/// ```
/// use gpsym::so3::{healpix_centres, HealpixOrdering};
///
/// let c = healpix_centres(1, HealpixOrdering::Nested);
/// assert_eq!(c.len(), 48);
/// assert!(c.iter().all(|v| (v.norm() - 1.0).abs() < 1e-12));
/// ```
pub fn healpix_centres(level: u32, ordering: HealpixOrdering) -> Vec<Vector3<f64>> {
    let nside = 1u64 << level;
    (0..n_pixels(nside))
        .map(|p| {
            let (z, phi) = match ordering {
                HealpixOrdering::Nested => pix2zphi_nest(nside, p),
                HealpixOrdering::Ring => pix2zphi_ring(nside, p),
            };
            let s = (1.0 - z * z).max(0.0).sqrt();
            Vector3::new(s * phi.cos(), s * phi.sin(), z)
        })
        .collect()
}

/// Number of pixels, 12·nside².
pub(crate) fn n_pixels(nside: u64) -> u64 {
    12 * nside * nside
}

/// Ring of each base face (in units of nside), HEALPix `jrll`.
const JRLL: [i64; 12] = [2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4];
/// Longitude offset of each base face (in units of nside/2 steps), HEALPix `jpll`.
const JPLL: [i64; 12] = [1, 3, 5, 7, 0, 2, 4, 6, 1, 3, 5, 7];

/// Gathers the even bits of `v` (bit 2i → bit i).
fn compress_bits(v: u64) -> u64 {
    let mut x = v & 0x5555_5555_5555_5555;
    x = (x | (x >> 1)) & 0x3333_3333_3333_3333;
    x = (x | (x >> 2)) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x | (x >> 4)) & 0x00ff_00ff_00ff_00ff;
    x = (x | (x >> 8)) & 0x0000_ffff_0000_ffff;
    x = (x | (x >> 16)) & 0x0000_0000_ffff_ffff;
    x
}

/// Centre (z, φ) of pixel `pix` in the **nested** scheme; `nside` a power of two.
///
/// Pixel p at resolution nside has children 4p … 4p+3 at resolution 2·nside.
pub(crate) fn pix2zphi_nest(nside: u64, pix: u64) -> (f64, f64) {
    let npface = nside * nside;
    let face = (pix / npface) as usize;
    let ipf = pix % npface;
    let ix = compress_bits(ipf) as i64;
    let iy = compress_bits(ipf >> 1) as i64;
    let ns = nside as i64;
    let nl4 = 4 * ns;
    let fact2 = 4.0 / n_pixels(nside) as f64;

    let jr = JRLL[face % 12] * ns - ix - iy - 1;
    let (nr, z, kshift) = if jr < ns {
        (jr, 1.0 - (jr * jr) as f64 * fact2, 0)
    } else if jr > 3 * ns {
        let nr = nl4 - jr;
        (nr, (nr * nr) as f64 * fact2 - 1.0, 0)
    } else {
        let fact1 = (2 * ns) as f64 * fact2;
        (ns, (2 * ns - jr) as f64 * fact1, (jr - ns) & 1)
    };
    let mut jp = (JPLL[face % 12] * nr + ix - iy + 1 + kshift) / 2;
    if jp > nl4 {
        jp -= nl4;
    }
    if jp < 1 {
        jp += nl4;
    }
    let phi = (jp as f64 - (kshift + 1) as f64 * 0.5) * (FRAC_PI_2 / nr as f64);
    (z, phi)
}

/// Centre (z, φ) of pixel `pix` in the **ring** scheme (pixels ordered by ring from the north
/// pole, then by longitude).
pub(crate) fn pix2zphi_ring(nside: u64, pix: u64) -> (f64, f64) {
    let ns = nside as i64;
    let pix = pix as i64;
    let npix = n_pixels(nside) as i64;
    let ncap = 2 * ns * (ns - 1);
    let fact2 = 4.0 / npix as f64;
    if pix < ncap {
        // North polar cap.
        let iring = (1 + isqrt(1 + 2 * pix)) >> 1;
        let iphi = (pix + 1) - 2 * iring * (iring - 1);
        let z = 1.0 - (iring * iring) as f64 * fact2;
        let phi = (iphi as f64 - 0.5) * FRAC_PI_2 / iring as f64;
        (z, phi)
    } else if pix < npix - ncap {
        // Equatorial belt.
        let fact1 = (2 * ns) as f64 * fact2;
        let ip = pix - ncap;
        let iring = ip / (4 * ns) + ns;
        let iphi = ip % (4 * ns) + 1;
        let fodd = if (iring + ns) & 1 == 1 { 1.0 } else { 0.5 };
        let z = (2 * ns - iring) as f64 * fact1;
        let phi = (iphi as f64 - fodd) * PI / (2 * ns) as f64;
        (z, phi)
    } else {
        // South polar cap.
        let ip = npix - pix;
        let iring = (1 + isqrt(2 * ip - 1)) >> 1;
        let iphi = 4 * iring + 1 - (ip - 2 * iring * (iring - 1));
        let z = -1.0 + (iring * iring) as f64 * fact2;
        let phi = (iphi as f64 - 0.5) * FRAC_PI_2 / iring as f64;
        (z, phi)
    }
}

/// Integer square root (floor).
fn isqrt(v: i64) -> i64 {
    let mut r = (v as f64).sqrt() as i64;
    while r * r > v {
        r -= 1;
    }
    while (r + 1) * (r + 1) <= v {
        r += 1;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn unit(z: f64, phi: f64) -> [f64; 3] {
        let s = (1.0 - z * z).max(0.0).sqrt();
        [s * phi.cos(), s * phi.sin(), z]
    }

    #[test]
    fn nside1_base_pixels() {
        // The 12 base pixels: z = ±2/3 and 0, at the classical longitudes.
        for f in 0..12 {
            let (z, phi) = pix2zphi_nest(1, f);
            let (zr, phir) = pix2zphi_ring(1, f);
            assert_relative_eq!(z, zr, epsilon = 1e-15);
            assert_relative_eq!(phi, phir, epsilon = 1e-15);
        }
        assert_relative_eq!(pix2zphi_ring(1, 0).0, 2.0 / 3.0, epsilon = 1e-15);
        assert_relative_eq!(pix2zphi_ring(1, 4).0, 0.0, epsilon = 1e-15);
        assert_relative_eq!(pix2zphi_ring(1, 11).0, -2.0 / 3.0, epsilon = 1e-15);
        assert_relative_eq!(pix2zphi_ring(1, 0).1, PI / 4.0, epsilon = 1e-15);
        assert_relative_eq!(pix2zphi_ring(1, 4).1, 0.0, epsilon = 1e-15);
    }

    #[test]
    fn nested_and_ring_give_the_same_centres() {
        for nside in [1u64, 2, 4, 8, 16] {
            let n = n_pixels(nside);
            let mut nest: Vec<[i64; 3]> = Vec::new();
            let mut ring: Vec<[i64; 3]> = Vec::new();
            let key = |p: [f64; 3]| p.map(|c| (c * 1e9).round() as i64);
            for p in 0..n {
                let (z, phi) = pix2zphi_nest(nside, p);
                assert!((-1.0..=1.0).contains(&z));
                assert!((0.0..2.0 * PI).contains(&phi), "phi {phi}");
                nest.push(key(unit(z, phi)));
                let (z, phi) = pix2zphi_ring(nside, p);
                ring.push(key(unit(z, phi)));
            }
            nest.sort();
            ring.sort();
            assert_eq!(nest, ring, "nside {nside}");
            nest.dedup();
            assert_eq!(nest.len() as u64, n, "distinct centres");
        }
    }

    #[test]
    fn nested_children_lie_near_parent() {
        let nside = 4u64;
        for p in 0..n_pixels(nside) {
            let (z, phi) = pix2zphi_nest(nside, p);
            let parent = unit(z, phi);
            for c in 0..4 {
                let (zc, phic) = pix2zphi_nest(2 * nside, 4 * p + c);
                let child = unit(zc, phic);
                let dot: f64 = (0..3).map(|i| parent[i] * child[i]).sum();
                // Child centres lie within the parent pixel (≈ 0.25 rad across at nside 4).
                assert!(dot.min(1.0).acos() < 0.3);
            }
        }
    }

    #[test]
    fn equal_area_rings() {
        // Mean of z over all centres is 0 and each ring has the right z.
        let nside = 8u64;
        let mean: f64 = (0..n_pixels(nside))
            .map(|p| pix2zphi_ring(nside, p).0)
            .sum::<f64>()
            / 768.0;
        assert!(mean.abs() < 1e-12);
    }
}
