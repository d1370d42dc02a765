//! Random image backgrounds (where no object is drawn): uniform colours, linear gradients, value
//! noise, random rectangles. Each is a plain value, so a rendering is reproducible from it.

use rand::Rng;

/// What fills the pixels no object covers. Depth there stays 0 (no surface).
#[derive(Debug, Clone, PartialEq)]
pub enum Background {
    /// One colour.
    Uniform([u8; 3]),
    /// A linear gradient from `from` to `to` along the image direction `angle_rad` (0 = +u).
    Gradient {
        /// Colour at the start.
        from: [u8; 3],
        /// Colour at the end.
        to: [u8; 3],
        /// Direction of the gradient in the image, radians from +u towards +v.
        angle_rad: f64,
    },
    /// Bilinearly interpolated random colours on a grid of `cell_px` pixels.
    Noise {
        /// Grid spacing in pixels (≥ 1).
        cell_px: usize,
        /// Hash seed of the grid colours.
        seed: u64,
    },
    /// Axis-aligned rectangles `[x0, y0, x1, y1]` (exclusive end) over a base colour; later ones
    /// are drawn on top.
    Rectangles {
        /// Colour under the rectangles.
        base: [u8; 3],
        /// The rectangles and their colours.
        rects: Vec<([i64; 4], [u8; 3])>,
    },
}

impl Background {
    /// A random background of a random kind for a `width × height` image.
    pub fn random(rng: &mut impl Rng, width: usize, height: usize) -> Background {
        match rng.random_range(0..4u8) {
            0 => Background::Uniform(colour(rng)),
            1 => Background::Gradient {
                from: colour(rng),
                to: colour(rng),
                angle_rad: rng.random_range(0.0..std::f64::consts::TAU),
            },
            2 => Background::Noise {
                cell_px: rng.random_range(4..64),
                seed: rng.random(),
            },
            _ => {
                let (w, h) = (width.max(1) as i64, height.max(1) as i64);
                let n = rng.random_range(3..25);
                let rects = (0..n)
                    .map(|_| {
                        let x0 = rng.random_range(-w / 4..w);
                        let y0 = rng.random_range(-h / 4..h);
                        let x1 = x0 + rng.random_range(8..w / 2 + 9);
                        let y1 = y0 + rng.random_range(8..h / 2 + 9);
                        ([x0, y0, x1, y1], colour(rng))
                    })
                    .collect();
                Background::Rectangles {
                    base: colour(rng),
                    rects,
                }
            }
        }
    }

    /// The colour at pixel `(u, v)` of a `width × height` image.
    pub fn colour_at(&self, u: usize, v: usize, width: usize, height: usize) -> [u8; 3] {
        match self {
            Background::Uniform(c) => *c,
            Background::Gradient {
                from,
                to,
                angle_rad,
            } => {
                let (dx, dy) = (angle_rad.cos(), angle_rad.sin());
                // Project onto the direction; normalise over the image's extent along it.
                let half = 0.5 * (width as f64 * dx.abs() + height as f64 * dy.abs()).max(1.0);
                let s =
                    (u as f64 - 0.5 * width as f64) * dx + (v as f64 - 0.5 * height as f64) * dy;
                let a = (0.5 + 0.5 * s / half).clamp(0.0, 1.0);
                lerp(*from, *to, a)
            }
            Background::Noise { cell_px, seed } => {
                let c = (*cell_px).max(1) as f64;
                let (gx, gy) = (u as f64 / c, v as f64 / c);
                let (ix, iy) = (gx.floor() as u64, gy.floor() as u64);
                let (fx, fy) = (gx - gx.floor(), gy - gy.floor());
                let g = |x: u64, y: u64| hash_colour(*seed, x, y);
                let top = lerp(g(ix, iy), g(ix + 1, iy), fx);
                let bottom = lerp(g(ix, iy + 1), g(ix + 1, iy + 1), fx);
                lerp(top, bottom, fy)
            }
            Background::Rectangles { base, rects } => {
                let (x, y) = (u as i64, v as i64);
                rects
                    .iter()
                    .rev()
                    .find(|(r, _)| x >= r[0] && x < r[2] && y >= r[1] && y < r[3])
                    .map_or(*base, |(_, c)| *c)
            }
        }
    }
}

fn colour<R: Rng + ?Sized>(rng: &mut R) -> [u8; 3] {
    [rng.random(), rng.random(), rng.random()]
}

fn lerp(a: [u8; 3], b: [u8; 3], t: f64) -> [u8; 3] {
    std::array::from_fn(|i| (a[i] as f64 + (b[i] as f64 - a[i] as f64) * t).round() as u8)
}

/// A colour from a hash of (seed, x, y): splitmix64 finaliser.
fn hash_colour(seed: u64, x: u64, y: u64) -> [u8; 3] {
    let mut z =
        seed ^ x.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ y.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    [z as u8, (z >> 8) as u8, (z >> 16) as u8]
}
