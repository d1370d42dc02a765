//! `gpsym synth`: a synthetic BOP-format dataset of meshes at random poses, so training runs on a
//! fresh machine with no download.
//!
//! Entry points: [`SynthOptions`] (with T-LESS-like defaults), [`synthesize`].
//!
//! Each image holds 1…`max_objects` of the requested objects at uniformly random rotations,
//! distances in `distance_mm` (raised per object so its crop fits the image) and image positions
//! that keep the object inside the frame; random colours / procedural textures, a random light,
//! a random background, 0…`max_occluders` random boxes between the camera and an object,
//! Gaussian depth and uniform colour noise. Occluders appear in depth and colour but have no
//! annotation. Every image draws from its own random stream (seed, image index), so the output
//! is byte-identical for a seed whatever the thread count. Layout: `DIR/<scene:06d>/` BOP scenes (see
//! [`crate::bop::scene`]), `DIR/camera.json` (BOP's camera file) and `DIR/synth_info.json`
//! (options and the model file of every object id).

use crate::bop::scene::{SceneImage, SceneObject, SceneWriter, model_paths};
use crate::mesh::Mesh;
use crate::mesh::shapes::cuboid;
use crate::render::{Appearance, Camera, RenderObject, RenderOptions, render, silhouette};
use crate::report::Unit;
use crate::{Error, Result};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What to synthesise.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthOptions {
    /// Folder of meshes (ids per [`model_paths`]).
    pub models_dir: PathBuf,
    /// Object ids to draw from.
    pub obj_ids: Vec<u32>,
    /// Number of images.
    pub n_images: usize,
    /// Random seed.
    pub seed: u64,
    /// Focal length u (pixels).
    pub fx: f64,
    /// Focal length v (pixels).
    pub fy: f64,
    /// Principal point u (pixels); `None` = image centre.
    pub cx: Option<f64>,
    /// Principal point v (pixels); `None` = image centre.
    pub cy: Option<f64>,
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// Object distance range (camera z, mm).
    pub distance_mm: [f64; 2],
    /// At most this many objects per image (at least 1).
    pub max_objects: usize,
    /// At most this many occluding boxes per image.
    pub max_occluders: usize,
    /// Depth noise standard deviation (mm).
    pub depth_noise_sigma_mm: f64,
    /// Colour noise standard deviation (0–255).
    pub rgb_noise_sigma: f64,
    /// depth_mm = raw × depth_scale (BOP; T-LESS uses 0.1).
    pub depth_scale: f64,
    /// Images per scene folder.
    pub images_per_scene: usize,
}

impl Default for SynthOptions {
    fn default() -> Self {
        let cam = Camera::primesense_640x480();
        SynthOptions {
            models_dir: PathBuf::new(),
            obj_ids: Vec::new(),
            n_images: 100,
            seed: 0,
            fx: cam.fx,
            fy: cam.fy,
            cx: None,
            cy: None,
            width: cam.width,
            height: cam.height,
            distance_mm: [600.0, 1100.0],
            max_objects: 3,
            max_occluders: 2,
            depth_noise_sigma_mm: 1.0,
            rgb_noise_sigma: 2.0,
            depth_scale: 0.1,
            images_per_scene: 1000,
        }
    }
}

impl SynthOptions {
    /// The camera these options describe.
    pub fn camera(&self) -> Camera {
        Camera {
            fx: self.fx,
            fy: self.fy,
            cx: self.cx.unwrap_or(self.width as f64 / 2.0),
            cy: self.cy.unwrap_or(self.height as f64 / 2.0),
            width: self.width,
            height: self.height,
        }
    }

    fn validate(&self) -> Result<()> {
        self.camera().validate()?;
        let bad = |m: String| Err(Error::InvalidOption(m));
        if self.obj_ids.is_empty() {
            return bad("no object ids given".into());
        }
        let [d0, d1] = self.distance_mm;
        if !(d0.is_finite() && d1.is_finite() && d0 > 0.0 && d1 >= d0) {
            return bad(format!("distance range {d0}–{d1} mm is not 0 < min ≤ max"));
        }
        if !(self.depth_scale.is_finite() && self.depth_scale > 0.0) {
            return bad(format!("depth scale {} is not positive", self.depth_scale));
        }
        let noise_ok = |x: f64| x.is_finite() && x >= 0.0;
        if !(noise_ok(self.depth_noise_sigma_mm) && noise_ok(self.rgb_noise_sigma)) {
            return bad("noise levels must be finite and ≥ 0".into());
        }
        if self.max_objects == 0 || self.images_per_scene == 0 {
            return bad("max objects and images per scene must be ≥ 1".into());
        }
        // Each object and occluder is placed by rejection sampling and drawn into every pixel
        // it covers: far more than fit in an image only burns time.
        if self.max_objects > MAX_PER_IMAGE || self.max_occluders > MAX_PER_IMAGE {
            return bad(format!(
                "max objects {} / occluders {} per image: at most {MAX_PER_IMAGE} each (more do not fit in an image)",
                self.max_objects, self.max_occluders
            ));
        }
        // BOP numbers images with six digits per scene and scenes with six digits.
        if self.n_images > MAX_IMAGES || self.images_per_scene > MAX_IMAGES {
            return bad(format!(
                "{} images ({} per scene): at most {MAX_IMAGES} (BOP's six-digit image and scene ids)",
                self.n_images, self.images_per_scene
            ));
        }
        Ok(())
    }
}

/// The most objects, and the most occluders, [`synthesize`] places in one image.
pub const MAX_PER_IMAGE: usize = 100;

/// The most images [`synthesize`] writes in one dataset.
pub const MAX_IMAGES: usize = 999_999;

/// What [`synthesize`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SynthSummary {
    /// Images written.
    pub images: usize,
    /// Annotated object instances written.
    pub instances: usize,
    /// Scene folders written.
    pub scenes: usize,
}

struct Model {
    mesh: Mesh,
    path: PathBuf,
    mesh_to_mm: f64,
    /// Largest distance of a vertex from the model origin (mm).
    radius_mm: f64,
}

#[derive(Serialize)]
struct ModelInfo<'a> {
    path: &'a Path,
    mesh_to_mm: f64,
    radius_mm: f64,
}

#[derive(Serialize)]
struct SynthInfo<'a> {
    options: &'a SynthOptions,
    models: BTreeMap<u32, ModelInfo<'a>>,
}

#[derive(Serialize)]
struct CameraFile {
    cx: f64,
    cy: f64,
    depth_scale: f64,
    fx: f64,
    fy: f64,
    height: usize,
    width: usize,
}

/// A uniformly random rotation (Shoemake).
fn random_rotation(rng: &mut impl Rng) -> Matrix3<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = Quaternion::new(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    );
    *UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .matrix()
}

fn image_rng(seed: u64, index: usize) -> Pcg64 {
    // splitmix64 of (seed, index): independent, well-mixed streams per image.
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    Pcg64::seed_from_u64(z ^ (z >> 31))
}

struct Placed {
    model: usize,
    obj_id: u32,
    r_m2c: Matrix3<f64>,
    t_m2c_mm: Vector3<f64>,
    appearance: Appearance,
}

/// Random pose of a model: distance raised so its crop (≈ 1.25 × the projected diameter) fits
/// in 90 % of the shorter image side, then an image position keeping it inside the frame.
fn place(
    rng: &mut impl Rng,
    m: &Model,
    opts: &SynthOptions,
    cam: &Camera,
) -> (Matrix3<f64>, Vector3<f64>) {
    let f = cam.fx.max(cam.fy);
    let side = cam.width.min(cam.height) as f64;
    let d_fit = 1.25 * f * 2.0 * m.radius_mm / (0.9 * side);
    let d0 = opts.distance_mm[0].max(d_fit);
    let d1 = opts.distance_mm[1].max(d0);
    let d = if d1 > d0 {
        rng.random_range(d0..=d1)
    } else {
        d0
    };
    let r_px = f * m.radius_mm / d;
    let coord = |rng: &mut dyn rand::RngCore, size: usize| -> f64 {
        let lo = r_px + 2.0;
        let hi = size as f64 - 1.0 - r_px - 2.0;
        if hi > lo {
            rng.random_range(lo..=hi)
        } else {
            size as f64 / 2.0
        }
    };
    let u = coord(rng, cam.width);
    let v = coord(rng, cam.height);
    let t = cam.back_project(u, v, d);
    (random_rotation(rng), t)
}

/// Renders and writes one image; returns its instance count.
fn synth_image(
    index: usize,
    models: &[Model],
    ids: &[u32],
    opts: &SynthOptions,
    cam: &Camera,
    writer: &SceneWriter,
    im_id: u32,
) -> Result<usize> {
    let mut rng = image_rng(opts.seed, index);
    let n_obj = rng.random_range(1..=opts.max_objects);
    let placed: Vec<Placed> = (0..n_obj)
        .map(|_| {
            let model = rng.random_range(0..models.len());
            let (r_m2c, t_m2c_mm) = place(&mut rng, &models[model], opts, cam);
            Placed {
                model,
                obj_id: ids[model],
                r_m2c,
                t_m2c_mm,
                appearance: Appearance::random(&mut rng),
            }
        })
        .collect();
    // Occluders: boxes on the line of sight of a random object, nearer to the camera.
    let n_occ = rng.random_range(0..=opts.max_occluders);
    let mut occluders: Vec<(Mesh, Matrix3<f64>, Vector3<f64>, Appearance)> = Vec::new();
    for _ in 0..n_occ {
        let target = &placed[rng.random_range(0..placed.len())];
        let radius = models[target.model].radius_mm;
        let half: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.15..0.5) * radius + 3.0);
        let frac = rng.random_range(0.55..0.85);
        let offset = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            0.0,
        ) * radius;
        let t = target.t_m2c_mm * frac + offset * frac;
        occluders.push((
            cuboid(half[0], half[1], half[2], 1),
            random_rotation(&mut rng),
            t,
            Appearance::random(&mut rng),
        ));
    }
    let mut render_opts = RenderOptions {
        depth_noise_sigma_mm: opts.depth_noise_sigma_mm,
        rgb_noise_sigma: opts.rgb_noise_sigma,
        ..Default::default()
    };
    render_opts.randomize(&mut rng, cam.width, cam.height);

    let mut objects: Vec<RenderObject<'_>> = placed
        .iter()
        .map(|p| RenderObject {
            mesh: &models[p.model].mesh,
            r_m2c: p.r_m2c,
            t_m2c_mm: p.t_m2c_mm,
            mesh_to_mm: models[p.model].mesh_to_mm,
            appearance: p.appearance,
        })
        .collect();
    objects.extend(occluders.iter().map(|(mesh, r, t, a)| RenderObject {
        mesh,
        r_m2c: *r,
        t_m2c_mm: *t,
        mesh_to_mm: 1.0,
        appearance: *a,
    }));
    let img = render(&objects, cam, &render_opts)?;
    let max_mm = u16::MAX as f64 * opts.depth_scale;
    let depth_raw: Vec<u16> = img
        .depth_mm
        .iter()
        .map(|&d| {
            let d = d as f64;
            if d > 0.0 && d < max_mm {
                (d / opts.depth_scale).round() as u16
            } else {
                0
            }
        })
        .collect();
    let masks: Vec<(Vec<bool>, Vec<bool>)> = (0..placed.len())
        .map(|i| Ok((silhouette(&objects[i], cam)?, img.mask_of(i))))
        .collect::<Result<_>>()?;
    let image = SceneImage {
        cam_k: cam.k(),
        depth_scale: opts.depth_scale,
        width: cam.width,
        height: cam.height,
        rgb: &img.rgb,
        depth_raw: &depth_raw,
        objects: placed
            .iter()
            .zip(&masks)
            .map(|(p, (full, visib))| SceneObject {
                obj_id: p.obj_id,
                r_m2c: p.r_m2c,
                t_m2c_mm: p.t_m2c_mm,
                mask: full,
                mask_visib: visib,
            })
            .collect(),
    };
    writer.add_image(im_id, &image)?;
    Ok(placed.len())
}

/// Writes a synthetic BOP dataset into `out_dir` (which must be new or empty); `on_image` is
/// called once per finished image (for a progress bar).
pub fn synthesize(
    opts: &SynthOptions,
    out_dir: &Path,
    on_image: &(dyn Fn() + Sync),
) -> Result<SynthSummary> {
    opts.validate()?;
    if let Ok(mut entries) = std::fs::read_dir(out_dir)
        && entries.next().is_some()
    {
        return Err(Error::InvalidOption(format!(
            "{}: output folder is not empty (synth writes a new dataset)",
            out_dir.display()
        )));
    }
    let paths = model_paths(&opts.models_dir)?;
    let mut ids: Vec<u32> = opts.obj_ids.clone();
    ids.sort_unstable();
    ids.dedup();
    let models: Vec<Model> = ids
        .iter()
        .map(|id| {
            let path = paths.get(id).ok_or_else(|| {
                Error::InvalidOption(format!(
                    "object id {id} not in {} (ids there: {:?})",
                    opts.models_dir.display(),
                    paths.keys().collect::<Vec<_>>()
                ))
            })?;
            let mesh = Mesh::load(path)?;
            if mesh.is_point_cloud() {
                return Err(Error::File {
                    path: path.clone(),
                    message: "a point cloud cannot be rendered (no faces)".into(),
                });
            }
            let mesh_to_mm = Unit::guess(mesh.diameter()).to_mm();
            let radius_mm = mesh
                .vertices()
                .iter()
                .map(|v| v.coords.norm())
                .fold(0.0, f64::max)
                * mesh_to_mm;
            Ok(Model {
                mesh,
                path: path.clone(),
                mesh_to_mm,
                radius_mm,
            })
        })
        .collect::<Result<_>>()?;
    let cam = opts.camera();
    let n_scenes = opts.n_images.div_ceil(opts.images_per_scene);
    let writers: Vec<SceneWriter> = (0..n_scenes)
        .map(|s| SceneWriter::new(out_dir.join(format!("{s:06}"))))
        .collect();
    let instances: Vec<usize> = (0..opts.n_images)
        .into_par_iter()
        .map(|i| {
            let scene = i / opts.images_per_scene;
            let im_id = (i % opts.images_per_scene) as u32;
            let n = synth_image(i, &models, &ids, opts, &cam, &writers[scene], im_id)?;
            on_image();
            Ok(n)
        })
        .collect::<Result<_>>()?;
    for w in writers {
        w.finish()?;
    }
    let camera = CameraFile {
        cx: cam.cx,
        cy: cam.cy,
        depth_scale: opts.depth_scale,
        fx: cam.fx,
        fy: cam.fy,
        height: cam.height,
        width: cam.width,
    };
    crate::util::write_json_atomic(&out_dir.join("camera.json"), &camera)?;
    let info = SynthInfo {
        options: opts,
        models: ids
            .iter()
            .zip(&models)
            .map(|(&id, m)| {
                (
                    id,
                    ModelInfo {
                        path: &m.path,
                        mesh_to_mm: m.mesh_to_mm,
                        radius_mm: m.radius_mm,
                    },
                )
            })
            .collect(),
    };
    crate::util::write_json_atomic(&out_dir.join("synth_info.json"), &info)?;
    Ok(SynthSummary {
        images: opts.n_images,
        instances: instances.iter().sum(),
        scenes: n_scenes,
    })
}
