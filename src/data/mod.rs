//! ES6D training samples: RGB-XYZ crops from BOP scenes (es6d-reference §4.1), and their
//! augmentation (§5.1). Conventions: docs/data.md.
//!
//! Entry points:
//! - [`prepare_crop`]: one object instance of one frame → [`Crop`], or a [`SkipReason`].
//! - [`load_crops`]: every instance of a [`BopDataset`] (optionally some objects), in parallel,
//!   sorted by (scene_id, im_id, gt_index), with the skipped samples counted by reason.
//! - [`crops_for_image`]: the same for one image, to stream large datasets.
//! - [`augment`]: xyz noise, translation shift and colour jitter on a crop ([`AugmentOptions`]).
//! - [`crop_square`]: the square crop window of a mask box.

mod augment;

pub use augment::{AugmentOptions, augment};

use crate::Result;
use crate::bop::{BopDataset, Frame, GtRecord, ImageRecord};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// ImageNet mean (0–1 scale), RGB.
pub const IMAGENET_MEAN: [f32; 3] = [0.485, 0.456, 0.406];
/// ImageNet standard deviation (0–1 scale), RGB.
pub const IMAGENET_STD: [f32; 3] = [0.229, 0.224, 0.225];

/// How a map is resized to the network resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resize {
    /// Nearest neighbour (`src = ⌊dst · s / R⌋`, OpenCV `INTER_NEAREST`): every output point is
    /// a measured point. The reference's choice for T-LESS XYZ.
    Nearest,
    /// Bilinear with OpenCV's half-pixel centres (`INTER_LINEAR`); the reference's choice for
    /// YCB XYZ, and for RGB always.
    Bilinear,
}

/// Crop preparation options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CropOptions {
    /// Output side R (pixels); the reference uses 128.
    pub resolution: usize,
    /// Normalisation radius r_n (m): XYZ, t and model points are divided by it, points farther
    /// than it from p_c are dropped. 0.10 for T-LESS, 0.15 for YCB.
    pub r_n_m: f64,
    /// XYZ resize (RGB is always bilinear, the mask always nearest).
    pub xyz_resize: Resize,
    /// Fewer masked pixels with valid depth than this (at full resolution) → skipped.
    pub min_valid_points: usize,
}

impl Default for CropOptions {
    /// The reference's T-LESS settings: 128 px, r_n = 0.10 m, nearest XYZ, at least 32 points.
    fn default() -> Self {
        CropOptions {
            resolution: 128,
            r_n_m: 0.10,
            xyz_resize: Resize::Nearest,
            min_valid_points: 32,
        }
    }
}

impl CropOptions {
    /// The reference's YCB-Video settings: r_n = 0.15 m, bilinear XYZ.
    pub fn ycbv() -> Self {
        CropOptions {
            r_n_m: 0.15,
            xyz_resize: Resize::Bilinear,
            ..Default::default()
        }
    }
}

/// One training sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Crop {
    /// BOP object id.
    pub obj_id: u32,
    /// 6 · R · R, channel-major: x, y, z ((point − p_c) / r_n, camera frame; 0 off the mask),
    /// then r, g, b (ImageNet-normalised).
    pub input: Vec<f32>,
    /// R · R, 1 = object (visible, valid depth, within r_n of p_c).
    pub mask: Vec<f32>,
    /// R.
    pub resolution: usize,
    /// p_c: mean of the masked valid-depth points at full resolution, camera frame (m).
    pub centre_m: Vector3<f64>,
    /// r_n (m).
    pub r_n_m: f64,
    /// GT rotation model → camera.
    pub r_m2c: Matrix3<f32>,
    /// (t_m2c − p_c) / r_n.
    pub t_norm: Vector3<f32>,
    /// Scene id.
    pub scene_id: u32,
    /// Image id.
    pub im_id: u32,
    /// Instance index within the image.
    pub gt_index: usize,
    /// The crop window in the frame: `[left, top, side]` (pixels).
    pub window: [usize; 3],
}

impl Crop {
    /// Channel `c` (0–5) of the input, R · R values.
    pub fn channel(&self, c: usize) -> &[f32] {
        let n = self.resolution * self.resolution;
        &self.input[c * n..(c + 1) * n]
    }

    /// The GT translation in the camera frame (m): t_norm · r_n + p_c.
    pub fn t_m2c_m(&self) -> Vector3<f64> {
        self.t_norm.cast::<f64>() * self.r_n_m + self.centre_m
    }

    /// The camera-frame points (m) of the masked pixels: xyz · r_n + p_c.
    pub fn points_m(&self) -> Vec<Vector3<f64>> {
        let n = self.resolution * self.resolution;
        (0..n)
            .filter(|&k| self.mask[k] > 0.5)
            .map(|k| {
                Vector3::new(
                    self.input[k] as f64,
                    self.input[n + k] as f64,
                    self.input[2 * n + k] as f64,
                ) * self.r_n_m
                    + self.centre_m
            })
            .collect()
    }
}

/// Why an instance gives no training sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkipReason {
    /// The visible mask is empty.
    EmptyMask,
    /// Too few masked pixels with valid (non-zero) depth.
    TooFewValidDepth {
        /// How many there are.
        n: usize,
    },
    /// Depth, intrinsics or depth scale give non-finite points.
    NonFiniteDepth,
    /// The crop square does not fit in the image (the object is too close or too big).
    CropOutsideImage,
    /// No masked point lies within r_n of p_c.
    NoPointWithinRadius,
    /// The mask, colour and depth sizes disagree.
    SizeMismatch,
}

impl SkipReason {
    /// A stable key for counting (`skipped` of [`CropSet`]).
    pub fn kind(&self) -> &'static str {
        match self {
            SkipReason::EmptyMask => "empty_mask",
            SkipReason::TooFewValidDepth { .. } => "too_few_valid_depth",
            SkipReason::NonFiniteDepth => "non_finite_depth",
            SkipReason::CropOutsideImage => "crop_outside_image",
            SkipReason::NoPointWithinRadius => "no_point_within_radius",
            SkipReason::SizeMismatch => "size_mismatch",
        }
    }
}

impl std::fmt::Display for SkipReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SkipReason::EmptyMask => write!(f, "empty visible mask"),
            SkipReason::TooFewValidDepth { n } => {
                write!(f, "only {n} masked pixels with valid depth")
            }
            SkipReason::NonFiniteDepth => write!(f, "non-finite back-projected points"),
            SkipReason::CropOutsideImage => write!(f, "crop square larger than the image"),
            SkipReason::NoPointWithinRadius => write!(f, "no masked point within r_n of p_c"),
            SkipReason::SizeMismatch => write!(f, "mask, colour and depth sizes disagree"),
        }
    }
}

/// The square crop window `(left, top, side)` for a mask box `[x, y, w, h]`: side
/// s = max(w, h) + 2⌊max(w, h)/8⌋, centred on the box, then shifted (not clipped) to lie inside
/// the `width × height` image. `None` for an empty box or when s exceeds the image.
///
/// ```
/// use gpsym::data::crop_square;
/// assert_eq!(crop_square([100, 50, 40, 80], 640, 480), Some((70, 40, 100)));
/// assert_eq!(crop_square([0, 0, 16, 16], 640, 480), Some((0, 0, 20)));
/// ```
pub fn crop_square(bbox: [i32; 4], width: usize, height: usize) -> Option<(usize, usize, usize)> {
    let [x, y, w, h] = bbox.map(|v| v as i64);
    if w <= 0 || h <= 0 {
        return None;
    }
    let m = w.max(h);
    let s = m + 2 * (m / 8);
    if s > width as i64 || s > height as i64 {
        return None;
    }
    let left = (x + w / 2 - s / 2).clamp(0, width as i64 - s);
    let top = (y + h / 2 - s / 2).clamp(0, height as i64 - s);
    Some((left as usize, top as usize, s as usize))
}

/// Nearest source index of output index `i` when resizing `s` → `r` (OpenCV INTER_NEAREST).
fn nearest(i: usize, s: usize, r: usize) -> usize {
    (i * s / r).min(s - 1)
}

/// Bilinear source indices and weight for output index `i`, `s` → `r` (OpenCV INTER_LINEAR).
fn linear(i: usize, s: usize, r: usize) -> (usize, usize, f32) {
    let f = ((i as f64 + 0.5) * s as f64 / r as f64 - 0.5).max(0.0);
    let i0 = (f.floor() as usize).min(s - 1);
    let i1 = (i0 + 1).min(s - 1);
    (i0, i1, (f - i0 as f64) as f32)
}

/// Resizes a `s × s` single-channel map to `r × r`.
fn resize(src: &[f32], s: usize, r: usize, how: Resize) -> Vec<f32> {
    let mut out = vec![0f32; r * r];
    match how {
        Resize::Nearest => {
            for i in 0..r {
                let si = nearest(i, s, r);
                for j in 0..r {
                    out[i * r + j] = src[si * s + nearest(j, s, r)];
                }
            }
        }
        Resize::Bilinear => {
            for i in 0..r {
                let (y0, y1, wy) = linear(i, s, r);
                for j in 0..r {
                    let (x0, x1, wx) = linear(j, s, r);
                    let top = src[y0 * s + x0] * (1.0 - wx) + src[y0 * s + x1] * wx;
                    let bottom = src[y1 * s + x0] * (1.0 - wx) + src[y1 * s + x1] * wx;
                    out[i * r + j] = top * (1.0 - wy) + bottom * wy;
                }
            }
        }
    }
    out
}

/// Prepares one crop exactly as the reference (es6d-reference §4.1): square window around the
/// visible mask, back-projected XYZ (no half-pixel offset), centred on p_c (mean of the masked
/// valid-depth points, full resolution), background 0, resized, points beyond r_n dropped from
/// XYZ and mask, divided by r_n; RGB ImageNet-normalised; channels x, y, z, r, g, b.
///
/// The mask used is `mask_visib ∧ depth > 0`: a masked pixel without depth has no point.
pub fn prepare_crop(
    frame: &Frame,
    mask_visib: &[bool],
    record: &ImageRecord,
    gt: &GtRecord,
    opts: &CropOptions,
) -> std::result::Result<Crop, SkipReason> {
    let (w, h) = (frame.width, frame.height);
    let n_px = w * h;
    if mask_visib.len() != n_px || frame.rgb.len() != n_px || frame.depth_raw.len() != n_px {
        return Err(SkipReason::SizeMismatch);
    }
    let bbox = crate::bop::scene::mask_bbox(mask_visib, w);
    if bbox[2] <= 0 {
        return Err(SkipReason::EmptyMask);
    }
    let (fx, fy, cx, cy) = (
        record.cam_k[(0, 0)],
        record.cam_k[(1, 1)],
        record.cam_k[(0, 2)],
        record.cam_k[(1, 2)],
    );
    let to_m = record.depth_scale * 0.001;
    let point = |k: usize| -> Vector3<f64> {
        let z = frame.depth_raw[k] as f64 * to_m;
        let (u, v) = ((k % w) as f64, (k / w) as f64);
        Vector3::new((u - cx) * z / fx, (v - cy) * z / fy, z)
    };
    let valid = |k: usize| mask_visib[k] && frame.depth_raw[k] > 0;

    // p_c over the whole mask at full resolution.
    let (mut sum, mut n) = (Vector3::zeros(), 0usize);
    for k in (0..n_px).filter(|&k| valid(k)) {
        sum += point(k);
        n += 1;
    }
    if n < opts.min_valid_points.max(1) {
        return Err(SkipReason::TooFewValidDepth { n });
    }
    let p_c = sum / n as f64;
    if !p_c.iter().all(|x| x.is_finite()) {
        return Err(SkipReason::NonFiniteDepth);
    }
    let (left, top, s) = crop_square(bbox, w, h).ok_or(SkipReason::CropOutsideImage)?;

    // Full-resolution crop maps: xyz (3 channels), mask, rgb (3 channels, 0–255).
    let mut xyz = vec![vec![0f32; s * s]; 3];
    let mut mask = vec![0f32; s * s];
    let mut rgb = vec![vec![0f32; s * s]; 3];
    for i in 0..s {
        for j in 0..s {
            let k = (top + i) * w + left + j;
            let c = i * s + j;
            for (ch, v) in frame.rgb[k].iter().enumerate() {
                rgb[ch][c] = *v as f32;
            }
            if valid(k) {
                let d = point(k) - p_c;
                for ch in 0..3 {
                    xyz[ch][c] = d[ch] as f32;
                }
                mask[c] = 1.0;
            }
        }
    }
    let r = opts.resolution.max(1);
    let mask_r = resize(&mask, s, r, Resize::Nearest);
    let mut xyz_r: Vec<Vec<f32>> = xyz
        .iter()
        .map(|c| resize(c, s, r, opts.xyz_resize))
        .collect();
    let rgb_r: Vec<Vec<f32>> = rgb
        .iter()
        .map(|c| resize(c, s, r, Resize::Bilinear))
        .collect();

    let r_n = opts.r_n_m as f32;
    let mut mask_out = vec![0f32; r * r];
    for k in 0..r * r {
        let p = [xyz_r[0][k], xyz_r[1][k], xyz_r[2][k]];
        let keep = mask_r[k] > 0.5 && (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() <= r_n;
        for c in xyz_r.iter_mut() {
            c[k] = if keep { c[k] / r_n } else { 0.0 };
        }
        mask_out[k] = if keep { 1.0 } else { 0.0 };
    }
    if !mask_out.iter().any(|&m| m > 0.0) {
        return Err(SkipReason::NoPointWithinRadius);
    }
    let mut input = Vec::with_capacity(6 * r * r);
    for c in &xyz_r {
        input.extend_from_slice(c);
    }
    for (ch, c) in rgb_r.iter().enumerate() {
        let (mean, std) = (IMAGENET_MEAN[ch] * 255.0, IMAGENET_STD[ch] * 255.0);
        input.extend(c.iter().map(|v| (v - mean) / std));
    }
    if !input.iter().all(|x| x.is_finite()) {
        return Err(SkipReason::NonFiniteDepth);
    }
    let t_norm = ((gt.t_m2c_mm * 0.001 - p_c) / opts.r_n_m).cast::<f32>();
    if !t_norm.iter().all(|x| x.is_finite()) {
        return Err(SkipReason::NonFiniteDepth);
    }
    Ok(Crop {
        obj_id: gt.obj_id,
        input,
        mask: mask_out,
        resolution: r,
        centre_m: p_c,
        r_n_m: opts.r_n_m,
        r_m2c: gt.r_m2c.cast::<f32>(),
        t_norm,
        scene_id: record.scene_id,
        im_id: record.im_id,
        gt_index: gt.gt_index,
        window: [left, top, s],
    })
}

/// Crops and skips of a dataset.
#[derive(Debug, Clone, Default)]
pub struct CropSet {
    /// The crops, sorted by (scene_id, im_id, gt_index).
    pub crops: Vec<Crop>,
    /// Skipped instances per reason ([`SkipReason::kind`]).
    pub skipped: BTreeMap<String, usize>,
}

/// The crops of one image's instances (of `obj_ids`, when given), in gt order. File errors
/// (missing or unreadable images and masks, a mask of another size) are errors naming the file;
/// degenerate samples are `Err(reason)`.
pub fn crops_for_image(
    dataset: &BopDataset,
    record: &ImageRecord,
    obj_ids: Option<&[u32]>,
    opts: &CropOptions,
) -> Result<Vec<std::result::Result<Crop, SkipReason>>> {
    let wanted: Vec<&GtRecord> = record
        .gts
        .iter()
        .filter(|g| obj_ids.is_none_or(|ids| ids.contains(&g.obj_id)))
        .collect();
    if wanted.is_empty() {
        return Ok(Vec::new());
    }
    let frame = dataset.load_frame(record)?;
    wanted
        .into_iter()
        .map(|gt| {
            let mask = dataset.load_mask_visib_checked(record, gt.gt_index, &frame)?;
            Ok(prepare_crop(&frame, &mask, record, gt, opts))
        })
        .collect()
}

/// Every instance of the dataset (of `obj_ids`, when given) as a crop, in parallel over images;
/// degenerate ones are counted in `skipped`, never fatal.
pub fn load_crops(
    dataset: &BopDataset,
    obj_ids: Option<&[u32]>,
    opts: &CropOptions,
) -> Result<CropSet> {
    let per_image: Vec<Vec<std::result::Result<Crop, SkipReason>>> = dataset
        .images()
        .par_iter()
        .map(|rec| crops_for_image(dataset, rec, obj_ids, opts))
        .collect::<Result<_>>()?;
    let mut set = CropSet::default();
    for r in per_image.into_iter().flatten() {
        match r {
            Ok(c) => set.crops.push(c),
            Err(reason) => *set.skipped.entry(reason.kind().to_string()).or_insert(0) += 1,
        }
    }
    Ok(set)
}

#[cfg(test)]
mod tests;
