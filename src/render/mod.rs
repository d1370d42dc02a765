//! A CPU rasteriser for synthetic RGB-D training images with instance masks.
//!
//! Entry points:
//! - [`render`]: objects at poses → [`Rendering`] (depth in mm, RGB, per-pixel instance index).
//! - [`silhouette`]: one object's full (unoccluded) mask, for BOP's `mask/` and `px_count_all`.
//! - [`Camera`]: pinhole intrinsics, OpenCV convention: +z forward, `s·[u, v, 1]ᵀ = K (R x + t)`,
//!   pixel `(u, v)` = (column, row) has its centre at the integer coordinates, so back-projecting
//!   with `x = (u − c_x) z / f_x` (no half-pixel offset, as BOP and ES6D do) lands on the surface.
//! - [`Background`], [`Appearance`]: random backgrounds and procedural object colours.
//! - [`point_triangle_distance`]: exact distance, to check depth against the posed mesh.
//!
//! Depth is the camera z of the nearest surface (perspective-correct: 1/z is interpolated in
//! screen space), 0 where no object is drawn. Shading is Lambert with flat face normals facing the
//! camera, from a directional light, plus ambient. Everything is deterministic for the inputs
//! (depth and colour noise come from `RenderOptions::seed`), independent of the thread count.

mod background;
mod distance;
mod raster;

pub use background::Background;
pub use distance::{closest_point_on_triangle, point_triangle_distance, surface_distances_mm};

use crate::mesh::Mesh;
use crate::{Error, Result};
use nalgebra::{Matrix3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;

/// Pinhole camera intrinsics and image size (pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Focal length along u (pixels).
    pub fx: f64,
    /// Focal length along v (pixels).
    pub fy: f64,
    /// Principal point u (pixels).
    pub cx: f64,
    /// Principal point v (pixels).
    pub cy: f64,
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
}

impl Camera {
    /// The T-LESS Primesense focal lengths with the principal point at the image centre:
    /// `f ≈ 1075 px` (YCB-V's camera is within 1 % of it), a 640 × 480 image.
    pub fn primesense_640x480() -> Camera {
        Camera {
            fx: 1075.65,
            fy: 1073.90,
            cx: 320.0,
            cy: 240.0,
            width: 640,
            height: 480,
        }
    }

    /// The 3 × 3 intrinsic matrix K.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// A camera from K (focal lengths and principal point) and an image size.
    pub fn from_k(k: &Matrix3<f64>, width: usize, height: usize) -> Camera {
        Camera {
            fx: k[(0, 0)],
            fy: k[(1, 1)],
            cx: k[(0, 2)],
            cy: k[(1, 2)],
            width,
            height,
        }
    }

    /// Checks the camera is usable: finite positive focal lengths, a non-empty image.
    pub fn validate(&self) -> Result<()> {
        let ok = [self.fx, self.fy].iter().all(|f| f.is_finite() && *f > 0.0)
            && self.cx.is_finite()
            && self.cy.is_finite()
            && self.width > 0
            && self.height > 0
            && self.width.saturating_mul(self.height) <= 1 << 28;
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidOption(format!("unusable camera {self:?}")))
        }
    }

    /// The pixel `(u, v)` (continuous) that a camera-frame point (mm) projects to.
    pub fn project(&self, p_cam: &Vector3<f64>) -> [f64; 2] {
        [
            self.fx * p_cam.x / p_cam.z + self.cx,
            self.fy * p_cam.y / p_cam.z + self.cy,
        ]
    }

    /// The camera-frame point at pixel `(u, v)` with depth `z` (same unit as `z`).
    pub fn back_project(&self, u: f64, v: f64, z: f64) -> Vector3<f64> {
        Vector3::new((u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z)
    }
}

/// An object's surface colour, procedural in model coordinates (mm), so it moves with the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Appearance {
    /// One colour.
    Plain([u8; 3]),
    /// A 3-D checkerboard of `cell_mm` cubes in two colours.
    Checker {
        /// First colour.
        a: [u8; 3],
        /// Second colour.
        b: [u8; 3],
        /// Cube side (mm).
        cell_mm: f64,
    },
    /// Parallel stripes of period `period_mm` along model axis `axis` (0, 1, 2).
    Stripes {
        /// First colour.
        a: [u8; 3],
        /// Second colour.
        b: [u8; 3],
        /// Stripe period (mm).
        period_mm: f64,
        /// Model axis the stripes vary along.
        axis: usize,
    },
}

impl Appearance {
    /// A random appearance: plain, checker or stripes, random colours and scales.
    pub fn random(rng: &mut impl Rng) -> Appearance {
        let mut colour = || -> [u8; 3] { [rng.random(), rng.random(), rng.random()] };
        let (a, b) = (colour(), colour());
        match rng.random_range(0..3u8) {
            0 => Appearance::Plain(a),
            1 => Appearance::Checker {
                a,
                b,
                cell_mm: rng.random_range(5.0..30.0),
            },
            _ => Appearance::Stripes {
                a,
                b,
                period_mm: rng.random_range(5.0..40.0),
                axis: rng.random_range(0..3),
            },
        }
    }

    /// The albedo at a model-frame point (mm).
    pub fn albedo(&self, p_model_mm: &Vector3<f64>) -> [u8; 3] {
        match *self {
            Appearance::Plain(c) => c,
            Appearance::Checker { a, b, cell_mm } => {
                let s = cell_mm.max(1e-6);
                let k: i64 = (0..3).map(|i| (p_model_mm[i] / s).floor() as i64).sum();
                if k.rem_euclid(2) == 0 { a } else { b }
            }
            Appearance::Stripes {
                a,
                b,
                period_mm,
                axis,
            } => {
                let s = period_mm.max(1e-6);
                let x = p_model_mm[axis.min(2)] / s;
                if x - x.floor() < 0.5 { a } else { b }
            }
        }
    }
}

/// One object to draw: a mesh, its pose in the camera frame, its unit and colour.
#[derive(Debug, Clone, Copy)]
pub struct RenderObject<'a> {
    /// The triangle mesh (point clouds cannot be rendered).
    pub mesh: &'a Mesh,
    /// Rotation model → camera.
    pub r_m2c: Matrix3<f64>,
    /// Translation model → camera (mm).
    pub t_m2c_mm: Vector3<f64>,
    /// Millimetres per mesh unit (1 for BOP models, 1000 for metre meshes;
    /// [`crate::report::Unit::to_mm`]).
    pub mesh_to_mm: f64,
    /// Surface colour.
    pub appearance: Appearance,
}

/// Lighting, background and sensor noise.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Direction from the surface towards the light, camera frame (normalised internally).
    pub light_dir_cam: Vector3<f64>,
    /// Ambient fraction of the albedo (0–1); the rest is Lambertian.
    pub ambient: f64,
    /// What fills pixels without an object.
    pub background: Background,
    /// Standard deviation of Gaussian depth noise on surface pixels (mm); 0 = exact depth.
    pub depth_noise_sigma_mm: f64,
    /// Standard deviation of uniform per-channel colour noise (0–255 scale); 0 = none.
    pub rgb_noise_sigma: f64,
    /// Seed of the depth and colour noise.
    pub seed: u64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            light_dir_cam: Vector3::new(0.3, -0.5, -1.0),
            ambient: 0.3,
            background: Background::Uniform([0, 0, 0]),
            depth_noise_sigma_mm: 0.0,
            rgb_noise_sigma: 0.0,
            seed: 0,
        }
    }
}

impl RenderOptions {
    /// Random light (from the camera's hemisphere), ambient and background; the noise levels
    /// are left as given.
    pub fn randomize(&mut self, rng: &mut impl Rng, width: usize, height: usize) {
        let (a, b): (f64, f64) = (
            rng.random_range(0.0..std::f64::consts::TAU),
            rng.random_range(0.0..0.9),
        );
        // A light behind the camera (−z side), tilted up to ~64° off the optical axis.
        self.light_dir_cam = Vector3::new(b * a.cos(), b * a.sin(), -1.0);
        self.ambient = rng.random_range(0.15..0.5);
        self.background = Background::random(rng, width, height);
        self.seed = rng.random();
    }
}

/// The rendered images, row-major, `width × height`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendering {
    /// Depth (camera z, mm) of the nearest surface; 0 where there is none.
    pub depth_mm: Vec<f32>,
    /// Colour.
    pub rgb: Vec<[u8; 3]>,
    /// Index into the rendered objects slice of the visible object; −1 for background.
    pub instance: Vec<i32>,
    /// Image width.
    pub width: usize,
    /// Image height.
    pub height: usize,
}

impl Rendering {
    /// The visible mask of object `index`.
    pub fn mask_of(&self, index: usize) -> Vec<bool> {
        self.instance.iter().map(|&i| i == index as i32).collect()
    }
}

fn check_objects(objects: &[RenderObject<'_>], camera: &Camera) -> Result<()> {
    camera.validate()?;
    for o in objects {
        if o.mesh.faces().is_empty() {
            return Err(Error::InvalidOption(format!(
                "{}: a point cloud has no faces to render",
                o.mesh.source().display()
            )));
        }
        let finite = o.r_m2c.iter().all(|x| x.is_finite())
            && o.t_m2c_mm.iter().all(|x| x.is_finite())
            && o.mesh_to_mm.is_finite()
            && o.mesh_to_mm > 0.0;
        if !finite {
            return Err(Error::InvalidOption(format!(
                "{}: non-finite pose or unit scale",
                o.mesh.source().display()
            )));
        }
    }
    Ok(())
}

/// Renders `objects` (in front of the camera) into depth, RGB and an instance map.
///
/// ```
/// use gpsym::mesh::shapes::cuboid;
/// use gpsym::render::{render, Appearance, Camera, RenderObject, RenderOptions};
/// use nalgebra::{Matrix3, Vector3};
/// let cube = cuboid(50.0, 50.0, 50.0, 2);
/// let obj = RenderObject {
///     mesh: &cube,
///     r_m2c: Matrix3::identity(),
///     t_m2c_mm: Vector3::new(0.0, 0.0, 1000.0),
///     mesh_to_mm: 1.0,
///     appearance: Appearance::Plain([200, 100, 50]),
/// };
/// let cam = Camera::primesense_640x480();
/// let img = render(&[obj], &cam, &RenderOptions::default()).unwrap();
/// let centre = 240 * 640 + 320;
/// assert_eq!(img.instance[centre], 0);
/// approx::assert_relative_eq!(img.depth_mm[centre], 950.0, epsilon = 1e-3);
/// assert_eq!(img.instance[0], -1);
/// assert_eq!(img.depth_mm[0], 0.0);
/// ```
pub fn render(
    objects: &[RenderObject<'_>],
    camera: &Camera,
    opts: &RenderOptions,
) -> Result<Rendering> {
    check_objects(objects, camera)?;
    let (w, h) = (camera.width, camera.height);
    let zb = raster::rasterize(objects, camera);
    let light = opts
        .light_dir_cam
        .try_normalize(1e-12)
        .unwrap_or_else(|| Vector3::new(0.0, 0.0, -1.0));
    let ambient = opts.ambient.clamp(0.0, 1.0);
    // Model-frame inverse poses for the procedural textures.
    let r_c2m: Vec<Matrix3<f64>> = objects.iter().map(|o| o.r_m2c.transpose()).collect();

    let mut depth_mm = vec![0f32; w * h];
    let mut rgb = vec![[0u8; 3]; w * h];
    depth_mm
        .par_chunks_mut(w)
        .zip(rgb.par_chunks_mut(w))
        .enumerate()
        .for_each(|(v, (depth_row, rgb_row))| {
            // One noise stream per row: reproducible whatever the thread count.
            let mut normal = Normal {
                rng: Pcg64::seed_from_u64(opts.seed ^ (v as u64).wrapping_mul(0x9E37_79B9)),
                spare: None,
            };
            for u in 0..w {
                let k = v * w + u;
                let oi = zb.object[k];
                let colour = if oi < 0 {
                    opts.background.colour_at(u, v, w, h)
                } else {
                    let obj = &objects[oi as usize];
                    let z = zb.depth_mm[k];
                    let p_cam = camera.back_project(u as f64, v as f64, z);
                    let f = obj.mesh.faces()[zb.face[k] as usize];
                    let [a, b, c] = obj.mesh.triangle(&f);
                    let n_model = (b - a).cross(&(c - a));
                    let mut n = (obj.r_m2c * n_model)
                        .try_normalize(1e-300)
                        .unwrap_or_else(|| -p_cam.normalize());
                    if n.dot(&p_cam) > 0.0 {
                        n = -n;
                    }
                    let shade = ambient + (1.0 - ambient) * n.dot(&light).max(0.0);
                    let p_model = r_c2m[oi as usize] * (p_cam - obj.t_m2c_mm);
                    let albedo = obj.appearance.albedo(&p_model);
                    let mut z_out = z;
                    if opts.depth_noise_sigma_mm > 0.0 {
                        z_out = (z + opts.depth_noise_sigma_mm * normal.next()).max(NEAR);
                    }
                    depth_row[u] = z_out as f32;
                    albedo.map(|x| (x as f64 * shade).round().clamp(0.0, 255.0) as u8)
                };
                rgb_row[u] = if opts.rgb_noise_sigma > 0.0 && opts.rgb_noise_sigma.is_finite() {
                    // Uniform with the requested σ: one draw per channel, where a Gaussian
                    // per channel of every pixel was most of the frame's time.
                    let half = (opts.rgb_noise_sigma * 3f64.sqrt()) as f32;
                    colour.map(|x| {
                        (x as f32 + normal.rng.random_range(-half..=half))
                            .round()
                            .clamp(0.0, 255.0) as u8
                    })
                } else {
                    colour
                };
            }
        });
    Ok(Rendering {
        depth_mm,
        rgb,
        instance: zb.object,
        width: w,
        height: h,
    })
}

/// Noisy depth never goes below this (mm), so it stays a valid (non-zero) measurement.
const NEAR: f64 = raster::NEAR_MM;

/// The full silhouette of one object as if alone in the scene (BOP's `mask/`).
pub fn silhouette(object: &RenderObject<'_>, camera: &Camera) -> Result<Vec<bool>> {
    check_objects(std::slice::from_ref(object), camera)?;
    let zb = raster::rasterize(std::slice::from_ref(object), camera);
    Ok(zb.object.iter().map(|&o| o == 0).collect())
}

/// Standard normal samples for the depth noise (Box–Muller, both outputs of each pair used).
struct Normal {
    rng: Pcg64,
    spare: Option<f64>,
}

impl Normal {
    fn next(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1: f64 = 1.0 - self.rng.random::<f64>(); // (0, 1]
        let u2: f64 = self.rng.random();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// The posed mesh's triangles in the camera frame (mm), for checks against rendered depth.
pub fn posed_triangles(object: &RenderObject<'_>) -> Vec<[Point3<f64>; 3]> {
    object
        .mesh
        .faces()
        .iter()
        .map(|f| {
            object.mesh.triangle(f).map(|p| {
                Point3::from(object.r_m2c * (p.coords * object.mesh_to_mm) + object.t_m2c_mm)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests;
