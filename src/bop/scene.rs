//! BOP scene datasets (`<split>/<scene_id:06d>/`): reading for training, writing for `gpsym synth`.
//!
//! Entry points:
//! - [`BopDataset::open`]: a split folder of scene folders, or one scene folder; the images sorted
//!   by (scene_id, im_id) with K, depth scale and GT poses ([`ImageRecord`], [`GtRecord`]).
//! - [`BopDataset::load_frame`], [`BopDataset::load_mask_visib`], [`BopDataset::load_mask`]: the
//!   pixels (`rgb/` as `.png` or `.jpg`, 16-bit `depth/`, `mask/`, `mask_visib/`).
//! - [`SceneWriter`]: writes a scene (`scene_camera.json`, `scene_gt.json`, `scene_gt_info.json`,
//!   `rgb/`, `depth/`, `mask/`, `mask_visib/`), every file atomically.
//! - [`model_paths`]: object id → mesh file of a models folder.
//!
//! Conventions (BOP): `cam_R_m2c` row-major, `cam_t_m2c` in mm, depth_mm = raw × depth_scale,
//! boxes `[x, y, w, h]` (−1s when empty), masks 0/255 8-bit PNGs named `<im_id>_<gt_index>.png`.

use super::image_io::{
    decode_jpeg, decode_png, to_gray, to_rgb, write_mask_png, write_rgb_png, write_u16_png,
};
use crate::{Error, Result};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One annotated object instance of an image.
#[derive(Debug, Clone, PartialEq)]
pub struct GtRecord {
    /// Position in the image's `scene_gt.json` list (names the mask files).
    pub gt_index: usize,
    /// BOP object id.
    pub obj_id: u32,
    /// Rotation model → camera.
    pub r_m2c: Matrix3<f64>,
    /// Translation model → camera (mm).
    pub t_m2c_mm: Vector3<f64>,
    /// Visible bounding box `[x, y, w, h]` (pixels; −1s when invisible).
    pub bbox_visib: [i32; 4],
    /// Visible fraction of the silhouette.
    pub visib_fract: f64,
    /// Visible pixels.
    pub px_count_visib: usize,
}

/// One image of a scene: camera and annotations (pixels are loaded on demand).
#[derive(Debug, Clone, PartialEq)]
pub struct ImageRecord {
    /// Scene id (the folder name).
    pub scene_id: u32,
    /// Image id within the scene.
    pub im_id: u32,
    /// Intrinsics K (pixels).
    pub cam_k: Matrix3<f64>,
    /// depth_mm = raw depth × depth_scale.
    pub depth_scale: f64,
    /// The annotated objects, in `scene_gt.json` order.
    pub gts: Vec<GtRecord>,
    /// The scene folder the image files live in.
    pub scene_dir: PathBuf,
}

/// The pixels of one image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Colour.
    pub rgb: Vec<[u8; 3]>,
    /// Raw 16-bit depth (0 = no measurement); mm = raw × depth_scale.
    pub depth_raw: Vec<u16>,
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
}

/// A BOP split (or one scene), its images sorted by (scene_id, im_id).
#[derive(Debug, Clone)]
pub struct BopDataset {
    root: PathBuf,
    images: Vec<ImageRecord>,
}

#[derive(Serialize, Deserialize)]
struct CameraJson {
    #[serde(rename = "cam_K")]
    cam_k: Vec<f64>,
    #[serde(default = "one")]
    depth_scale: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Serialize, Deserialize)]
struct GtJson {
    #[serde(rename = "cam_R_m2c")]
    cam_r_m2c: Vec<f64>,
    cam_t_m2c: Vec<f64>,
    obj_id: u32,
}

#[derive(Serialize, Deserialize)]
struct GtInfoJson {
    bbox_obj: [i32; 4],
    bbox_visib: [i32; 4],
    px_count_all: usize,
    px_count_valid: usize,
    px_count_visib: usize,
    visib_fract: f64,
}

fn file_err(path: &Path, message: impl Into<String>) -> Error {
    Error::File {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<BTreeMap<u32, T>> {
    let text = std::fs::read_to_string(path).map_err(|e| file_err(path, e.to_string()))?;
    let raw: BTreeMap<String, T> =
        serde_json::from_str(&text).map_err(|e| file_err(path, format!("bad JSON: {e}")))?;
    raw.into_iter()
        .map(|(k, v)| {
            k.trim()
                .parse::<u32>()
                .map(|id| (id, v))
                .map_err(|_| file_err(path, format!("key {k:?} is not an image id")))
        })
        .collect()
}

fn matrix3(v: &[f64], path: &Path, what: &str) -> Result<Matrix3<f64>> {
    if v.len() != 9 || !v.iter().all(|x| x.is_finite()) {
        return Err(file_err(
            path,
            format!("{what} needs 9 finite numbers, got {}", v.len()),
        ));
    }
    Ok(Matrix3::from_row_slice(v))
}

fn read_scene(scene_dir: &Path, scene_id: u32) -> Result<Vec<ImageRecord>> {
    let cam_path = scene_dir.join("scene_camera.json");
    let gt_path = scene_dir.join("scene_gt.json");
    let info_path = scene_dir.join("scene_gt_info.json");
    let cams: BTreeMap<u32, CameraJson> = read_json(&cam_path)?;
    let gts: BTreeMap<u32, Vec<GtJson>> = read_json(&gt_path)?;
    let infos: BTreeMap<u32, Vec<GtInfoJson>> = read_json(&info_path)?;
    let mut out = Vec::with_capacity(gts.len());
    for (im_id, gt_list) in gts {
        let cam = cams
            .get(&im_id)
            .ok_or_else(|| file_err(&cam_path, format!("no entry for image {im_id}")))?;
        let cam_k = matrix3(&cam.cam_k, &cam_path, &format!("image {im_id}: cam_K"))?;
        if !(cam.depth_scale.is_finite() && cam.depth_scale > 0.0) {
            return Err(file_err(
                &cam_path,
                format!(
                    "image {im_id}: depth_scale {} is not positive",
                    cam.depth_scale
                ),
            ));
        }
        let info = infos
            .get(&im_id)
            .ok_or_else(|| file_err(&info_path, format!("no entry for image {im_id}")))?;
        if info.len() != gt_list.len() {
            return Err(file_err(
                &info_path,
                format!(
                    "image {im_id}: {} entries but scene_gt.json has {}",
                    info.len(),
                    gt_list.len()
                ),
            ));
        }
        let mut records = Vec::with_capacity(gt_list.len());
        for (gt_index, (g, i)) in gt_list.iter().zip(info).enumerate() {
            let what = format!("image {im_id}, gt {gt_index}: cam_R_m2c");
            let r_m2c = matrix3(&g.cam_r_m2c, &gt_path, &what)?;
            if g.cam_t_m2c.len() != 3 || !g.cam_t_m2c.iter().all(|x| x.is_finite()) {
                return Err(file_err(
                    &gt_path,
                    format!("image {im_id}, gt {gt_index}: cam_t_m2c needs 3 finite numbers"),
                ));
            }
            records.push(GtRecord {
                gt_index,
                obj_id: g.obj_id,
                r_m2c,
                t_m2c_mm: Vector3::from_column_slice(&g.cam_t_m2c),
                bbox_visib: i.bbox_visib,
                visib_fract: i.visib_fract,
                px_count_visib: i.px_count_visib,
            });
        }
        out.push(ImageRecord {
            scene_id,
            im_id,
            cam_k,
            depth_scale: cam.depth_scale,
            gts: records,
            scene_dir: scene_dir.to_path_buf(),
        });
    }
    Ok(out)
}

impl BopDataset {
    /// Opens a split folder holding `<scene_id:06d>/` scene folders, or a single scene folder
    /// (its id from its name, 0 if the name is not a number). Reads and checks all JSON files;
    /// the pixels are read by [`BopDataset::load_frame`].
    pub fn open(dir: impl AsRef<Path>) -> Result<BopDataset> {
        let dir = dir.as_ref();
        let mut images = Vec::new();
        if dir.join("scene_gt.json").is_file() {
            let scene_id = dir
                .file_name()
                .and_then(|n| n.to_str())
                .and_then(|n| n.parse().ok())
                .unwrap_or(0);
            images = read_scene(dir, scene_id)?;
        } else {
            let entries = std::fs::read_dir(dir).map_err(|e| file_err(dir, e.to_string()))?;
            let mut scenes: Vec<(u32, PathBuf)> = entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.join("scene_gt.json").is_file())
                .filter_map(|p| {
                    let id = p.file_name()?.to_str()?.parse::<u32>().ok()?;
                    Some((id, p))
                })
                .collect();
            scenes.sort();
            if scenes.is_empty() {
                return Err(file_err(
                    dir,
                    "no BOP scene here: expected <scene_id>/scene_gt.json folders or a scene_gt.json",
                ));
            }
            for (id, p) in scenes {
                images.extend(read_scene(&p, id)?);
            }
        }
        images.sort_by_key(|r| (r.scene_id, r.im_id));
        Ok(BopDataset {
            root: dir.to_path_buf(),
            images,
        })
    }

    /// The folder the dataset was opened from.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// All images, sorted by (scene_id, im_id).
    pub fn images(&self) -> &[ImageRecord] {
        &self.images
    }

    /// Reads an image's colour (`rgb/<im_id>.png`, else `.jpg`) and depth (`depth/<im_id>.png`).
    pub fn load_frame(&self, record: &ImageRecord) -> Result<Frame> {
        let stem = format!("{:06}", record.im_id);
        let png_path = record.scene_dir.join("rgb").join(format!("{stem}.png"));
        let jpg_path = record.scene_dir.join("rgb").join(format!("{stem}.jpg"));
        let (rgb_path, colour) = if png_path.is_file() {
            (png_path.clone(), decode_png(&png_path)?)
        } else if jpg_path.is_file() {
            (jpg_path.clone(), decode_jpeg(&jpg_path)?)
        } else {
            return Err(file_err(
                &png_path,
                "missing colour image (no .png or .jpg)",
            ));
        };
        let rgb = to_rgb(&colour, &rgb_path)?;
        let depth_path = record.scene_dir.join("depth").join(format!("{stem}.png"));
        if !depth_path.is_file() {
            return Err(file_err(&depth_path, "missing depth image"));
        }
        let depth = decode_png(&depth_path)?;
        if (depth.width, depth.height) != (colour.width, colour.height) {
            return Err(file_err(
                &depth_path,
                format!(
                    "depth is {}×{} but {} is {}×{}",
                    depth.width,
                    depth.height,
                    rgb_path.display(),
                    colour.width,
                    colour.height
                ),
            ));
        }
        Ok(Frame {
            rgb,
            depth_raw: to_gray(&depth, &depth_path)?,
            width: depth.width,
            height: depth.height,
        })
    }

    /// Reads the visible mask `mask_visib/<im_id>_<gt_index>.png` (non-zero = object).
    pub fn load_mask_visib(&self, record: &ImageRecord, gt_index: usize) -> Result<Vec<bool>> {
        load_mask_file(&mask_path(record, "mask_visib", gt_index))
    }

    /// Reads the full (unoccluded) mask `mask/<im_id>_<gt_index>.png`.
    pub fn load_mask(&self, record: &ImageRecord, gt_index: usize) -> Result<Vec<bool>> {
        load_mask_file(&mask_path(record, "mask", gt_index))
    }

    /// Reads a mask and checks it has the frame's size.
    pub fn load_mask_visib_checked(
        &self,
        record: &ImageRecord,
        gt_index: usize,
        frame: &Frame,
    ) -> Result<Vec<bool>> {
        let path = mask_path(record, "mask_visib", gt_index);
        let m = load_mask_file(&path)?;
        if m.len() != frame.width * frame.height {
            return Err(file_err(
                &path,
                format!(
                    "mask has {} pixels, the frame {}×{}",
                    m.len(),
                    frame.width,
                    frame.height
                ),
            ));
        }
        Ok(m)
    }
}

fn mask_path(record: &ImageRecord, folder: &str, gt_index: usize) -> PathBuf {
    record
        .scene_dir
        .join(folder)
        .join(format!("{:06}_{:06}.png", record.im_id, gt_index))
}

fn load_mask_file(path: &Path) -> Result<Vec<bool>> {
    if !path.is_file() {
        return Err(file_err(path, "missing mask image"));
    }
    let d = decode_png(path)?;
    Ok(to_gray(&d, path)?.into_iter().map(|v| v > 0).collect())
}

/// BOP box `[x, y, w, h]` of a mask, `[-1, -1, -1, -1]` when empty.
pub fn mask_bbox(mask: &[bool], width: usize) -> [i32; 4] {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
    for (k, _) in mask.iter().enumerate().filter(|&(_, &m)| m) {
        let (x, y) = (k % width, k / width);
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    if x0 == usize::MAX {
        return [-1; 4];
    }
    [
        x0 as i32,
        y0 as i32,
        (x1 - x0 + 1) as i32,
        (y1 - y0 + 1) as i32,
    ]
}

/// One object instance to write with a [`SceneImage`].
#[derive(Debug, Clone, Copy)]
pub struct SceneObject<'a> {
    /// BOP object id.
    pub obj_id: u32,
    /// Rotation model → camera.
    pub r_m2c: Matrix3<f64>,
    /// Translation model → camera (mm).
    pub t_m2c_mm: Vector3<f64>,
    /// Full silhouette (as if unoccluded).
    pub mask: &'a [bool],
    /// Visible silhouette.
    pub mask_visib: &'a [bool],
}

/// One image to write with [`SceneWriter::add_image`].
#[derive(Debug, Clone)]
pub struct SceneImage<'a> {
    /// Intrinsics K.
    pub cam_k: Matrix3<f64>,
    /// depth_mm = raw × depth_scale.
    pub depth_scale: f64,
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    /// Colour, row-major.
    pub rgb: &'a [[u8; 3]],
    /// Raw depth, row-major.
    pub depth_raw: &'a [u16],
    /// The annotated objects (their order is the gt_index).
    pub objects: Vec<SceneObject<'a>>,
}

#[derive(Default)]
struct SceneJson {
    camera: BTreeMap<u32, CameraJson>,
    gt: BTreeMap<u32, Vec<GtJson>>,
    info: BTreeMap<u32, Vec<GtInfoJson>>,
}

/// Writes one BOP scene folder. [`SceneWriter::add_image`] may be called from several threads;
/// [`SceneWriter::finish`] writes the JSON files sorted by image id.
pub struct SceneWriter {
    dir: PathBuf,
    json: Mutex<SceneJson>,
}

impl SceneWriter {
    /// A writer for the scene folder `dir` (created as needed).
    pub fn new(dir: impl Into<PathBuf>) -> SceneWriter {
        SceneWriter {
            dir: dir.into(),
            json: Mutex::new(SceneJson::default()),
        }
    }

    /// Writes an image's `rgb/`, `depth/`, `mask/` and `mask_visib/` PNGs and records its JSON
    /// entries (with the `scene_gt_info.json` statistics computed from the masks).
    pub fn add_image(&self, im_id: u32, image: &SceneImage<'_>) -> Result<()> {
        let (w, h) = (image.width, image.height);
        let n = w * h;
        let bad = |what: &str, len: usize| {
            Error::InvalidOption(format!(
                "image {im_id} of {}: {what} has {len} pixels, expected {w}×{h}",
                self.dir.display()
            ))
        };
        if image.rgb.len() != n {
            return Err(bad("rgb", image.rgb.len()));
        }
        if image.depth_raw.len() != n {
            return Err(bad("depth", image.depth_raw.len()));
        }
        let stem = format!("{im_id:06}");
        write_rgb_png(
            &self.dir.join("rgb").join(format!("{stem}.png")),
            w,
            h,
            image.rgb,
        )?;
        write_u16_png(
            &self.dir.join("depth").join(format!("{stem}.png")),
            w,
            h,
            image.depth_raw,
        )?;
        let mut gts = Vec::new();
        let mut infos = Vec::new();
        for (gi, o) in image.objects.iter().enumerate() {
            if o.mask.len() != n {
                return Err(bad("mask", o.mask.len()));
            }
            if o.mask_visib.len() != n {
                return Err(bad("mask_visib", o.mask_visib.len()));
            }
            let name = format!("{stem}_{gi:06}.png");
            write_mask_png(&self.dir.join("mask").join(&name), w, h, o.mask)?;
            write_mask_png(&self.dir.join("mask_visib").join(&name), w, h, o.mask_visib)?;
            let px_count_all = o.mask.iter().filter(|&&m| m).count();
            let px_count_valid = o
                .mask
                .iter()
                .zip(image.depth_raw)
                .filter(|&(&m, &d)| m && d > 0)
                .count();
            let px_count_visib = o.mask_visib.iter().filter(|&&m| m).count();
            infos.push(GtInfoJson {
                bbox_obj: mask_bbox(o.mask, w),
                bbox_visib: mask_bbox(o.mask_visib, w),
                px_count_all,
                px_count_valid,
                px_count_visib,
                visib_fract: if px_count_all > 0 {
                    px_count_visib as f64 / px_count_all as f64
                } else {
                    0.0
                },
            });
            gts.push(GtJson {
                cam_r_m2c: o.r_m2c.transpose().iter().copied().collect(),
                cam_t_m2c: o.t_m2c_mm.iter().copied().collect(),
                obj_id: o.obj_id,
            });
        }
        let mut json = self
            .json
            .lock()
            .map_err(|_| Error::Analysis("scene writer lock poisoned".into()))?;
        json.camera.insert(
            im_id,
            CameraJson {
                cam_k: image.cam_k.transpose().iter().copied().collect(),
                depth_scale: image.depth_scale,
            },
        );
        json.gt.insert(im_id, gts);
        json.info.insert(im_id, infos);
        Ok(())
    }

    /// Writes `scene_camera.json`, `scene_gt.json` and `scene_gt_info.json`.
    pub fn finish(self) -> Result<()> {
        let json = self
            .json
            .into_inner()
            .map_err(|_| Error::Analysis("scene writer lock poisoned".into()))?;
        crate::util::write_json_atomic(&self.dir.join("scene_camera.json"), &json.camera)?;
        crate::util::write_json_atomic(&self.dir.join("scene_gt.json"), &json.gt)?;
        crate::util::write_json_atomic(&self.dir.join("scene_gt_info.json"), &json.info)
    }
}

/// Object id → mesh file of a models folder. Files named `obj_XXXXXX.ply` (BOP) give their id;
/// otherwise (e.g. the YCB tree of `<name>/textured.obj`) ids 1, 2, … follow the sorted order of
/// [`crate::mesh::find_meshes`].
pub fn model_paths(models_dir: &Path) -> Result<BTreeMap<u32, PathBuf>> {
    let files = crate::mesh::find_meshes(models_dir)?;
    let bop: BTreeMap<u32, PathBuf> = files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("ply")))
        .filter_map(|p| Some((super::object_id(p)?, p.clone())))
        .collect();
    if !bop.is_empty() {
        return Ok(bop);
    }
    Ok(files
        .into_iter()
        .enumerate()
        .map(|(i, p)| (i as u32 + 1, p))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny_image(cam_k: Matrix3<f64>) -> (Vec<[u8; 3]>, Vec<u16>, Vec<bool>, Vec<bool>) {
        let (w, h) = (8, 6);
        let rgb = (0..w * h).map(|k| [k as u8, 2 * k as u8, 255]).collect();
        let depth = (0..w * h).map(|k| (k * 1000) as u16).collect();
        let mask: Vec<bool> = (0..w * h).map(|k| (k % w) >= 2 && (k % w) < 6).collect();
        let visib: Vec<bool> = mask
            .iter()
            .enumerate()
            .map(|(k, &m)| m && k / w >= 3)
            .collect();
        let _ = cam_k;
        (rgb, depth, mask, visib)
    }

    #[test]
    fn written_scene_reads_back_equal() {
        let dir = tempfile::tempdir().unwrap();
        let scene = dir.path().join("000003");
        let k = Matrix3::new(500.0, 0.0, 3.5, 0.0, 501.0, 2.5, 0.0, 0.0, 1.0);
        let (rgb, depth, mask, visib) = tiny_image(k);
        let r = *nalgebra::Rotation3::from_euler_angles(0.1, 0.2, 0.3).matrix();
        let t = Vector3::new(1.5, -2.25, 700.125);
        let writer = SceneWriter::new(&scene);
        let image = SceneImage {
            cam_k: k,
            depth_scale: 0.1,
            width: 8,
            height: 6,
            rgb: &rgb,
            depth_raw: &depth,
            objects: vec![SceneObject {
                obj_id: 27,
                r_m2c: r,
                t_m2c_mm: t,
                mask: &mask,
                mask_visib: &visib,
            }],
        };
        writer.add_image(4, &image).unwrap();
        writer.finish().unwrap();
        for opened in [
            BopDataset::open(dir.path()).unwrap(),
            BopDataset::open(&scene).unwrap(),
        ] {
            let rec = &opened.images()[0];
            assert_eq!((rec.scene_id, rec.im_id), (3, 4));
            assert_eq!(rec.cam_k, k);
            assert_eq!(rec.depth_scale, 0.1);
            assert_eq!(rec.gts[0].r_m2c, r);
            assert_eq!(rec.gts[0].t_m2c_mm, t);
            assert_eq!(rec.gts[0].bbox_visib, [2, 3, 4, 3]);
            assert_eq!(rec.gts[0].visib_fract, 0.5);
            let frame = opened.load_frame(rec).unwrap();
            assert_eq!(frame.rgb, rgb);
            assert_eq!(frame.depth_raw, depth);
            assert_eq!(opened.load_mask_visib(rec, 0).unwrap(), visib);
            assert_eq!(opened.load_mask(rec, 0).unwrap(), mask);
        }
    }

    #[test]
    fn missing_keys_and_files_are_errors_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let scene = dir.path().join("000000");
        std::fs::create_dir_all(&scene).unwrap();
        std::fs::write(
            scene.join("scene_camera.json"),
            r#"{"0": {"depth_scale": 1.0}}"#,
        )
        .unwrap();
        std::fs::write(
            scene.join("scene_gt.json"),
            r#"{"0": [{"obj_id": 1, "cam_R_m2c": [1,0,0,0,1,0,0,0,1], "cam_t_m2c": [0,0,1]}]}"#,
        )
        .unwrap();
        std::fs::write(scene.join("scene_gt_info.json"), "{}").unwrap();
        let e = BopDataset::open(dir.path()).unwrap_err().to_string();
        assert!(
            e.contains("scene_camera.json") && e.contains("cam_K"),
            "{e}"
        );

        std::fs::write(
            scene.join("scene_camera.json"),
            r#"{"0": {"cam_K": [1,0,0,0,1,0,0,0,1], "depth_scale": 1.0}}"#,
        )
        .unwrap();
        let e = BopDataset::open(dir.path()).unwrap_err().to_string();
        assert!(e.contains("scene_gt_info.json"), "{e}");

        std::fs::write(
            scene.join("scene_gt_info.json"),
            r#"{"0": [{"bbox_obj": [0,0,1,1], "bbox_visib": [0,0,1,1], "px_count_all": 1,
                 "px_count_valid": 1, "px_count_visib": 1, "visib_fract": 1.0}]}"#,
        )
        .unwrap();
        let ds = BopDataset::open(dir.path()).unwrap();
        let e = ds.load_frame(&ds.images()[0]).unwrap_err().to_string();
        assert!(e.contains("000000.png") && e.contains("missing"), "{e}");
        let e = ds
            .load_mask_visib(&ds.images()[0], 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("mask_visib"), "{e}");

        // A corrupt .jpg colour image, then a depth image of another size, then a small mask.
        std::fs::create_dir_all(scene.join("rgb")).unwrap();
        std::fs::write(scene.join("rgb/000000.jpg"), b"not a jpeg").unwrap();
        let e = ds.load_frame(&ds.images()[0]).unwrap_err().to_string();
        assert!(e.contains("000000.jpg") && e.contains("JPEG"), "{e}");
        std::fs::remove_file(scene.join("rgb/000000.jpg")).unwrap();
        write_rgb_png(&scene.join("rgb/000000.png"), 4, 3, &[[1, 2, 3]; 12]).unwrap();
        write_u16_png(&scene.join("depth/000000.png"), 4, 2, &[7; 8]).unwrap();
        let e = ds.load_frame(&ds.images()[0]).unwrap_err().to_string();
        assert!(e.contains("depth/000000.png") && e.contains("4×2"), "{e}");
        write_u16_png(&scene.join("depth/000000.png"), 4, 3, &[7; 12]).unwrap();
        let frame = ds.load_frame(&ds.images()[0]).unwrap();
        assert_eq!(frame.depth_raw, vec![7; 12]);
        write_mask_png(
            &scene.join("mask_visib/000000_000000.png"),
            2,
            2,
            &[true; 4],
        )
        .unwrap();
        let e = ds
            .load_mask_visib_checked(&ds.images()[0], 0, &frame)
            .unwrap_err()
            .to_string();
        assert!(e.contains("mask_visib/000000_000000.png"), "{e}");
        assert!(BopDataset::open(dir.path().join("nope")).is_err());
    }

    #[test]
    fn model_paths_use_bop_ids_or_sorted_order() {
        let dir = tempfile::tempdir().unwrap();
        let cube = crate::mesh::shapes::cuboid(1.0, 1.0, 1.0, 1).to_ply_ascii();
        std::fs::write(dir.path().join("obj_000027.ply"), &cube).unwrap();
        std::fs::write(dir.path().join("obj_000005.ply"), &cube).unwrap();
        let m = model_paths(dir.path()).unwrap();
        assert_eq!(m.keys().copied().collect::<Vec<_>>(), vec![5, 27]);

        let ycb = tempfile::tempdir().unwrap();
        for name in ["b_thing", "a_thing"] {
            std::fs::create_dir_all(ycb.path().join(name)).unwrap();
            std::fs::write(ycb.path().join(name).join("mesh.ply"), &cube).unwrap();
        }
        let m = model_paths(ycb.path()).unwrap();
        assert!(m[&1].ends_with("a_thing/mesh.ply"));
        assert!(m[&2].ends_with("b_thing/mesh.ply"));
    }
}
