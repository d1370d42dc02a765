//! Training samples and batches: from prepared crops to the tensors the network and the losses
//! take, and from the network's per-pixel outputs to the pixels a loss looks at.
//!
//! Entry points: [`Sample`] (a prepared crop, [`crate::data::Crop`]), [`valid_output_pixels`],
//! [`Batch::new`] (stack samples and choose each one's loss pixels), [`gather_prediction`]
//! (the predicted pose of each chosen pixel for the sample's own class).

use burn::prelude::*;

use super::loss::PosePrediction;
use super::model::XyzNetOutput;

/// The training sample is the data module's crop.
pub use crate::data::Crop as Sample;

/// The valid output pixels of a crop: the mask at the top-left pixel of each 4×4 block (the
/// reference tests the x channel for non-zero there, the same pixels up to points exactly on the
/// x = 0 plane). Row-major indices into the `(R/4)²` output map.
pub fn valid_output_pixels(crop: &Sample) -> Vec<usize> {
    let r = crop.resolution;
    let side = r / 4;
    let mut out = Vec::new();
    for row in 0..side {
        for col in 0..side {
            if crop
                .mask
                .get((4 * row) * r + 4 * col)
                .is_some_and(|m| *m > 0.5)
            {
                out.push(row * side + col);
            }
        }
    }
    out
}

/// A stacked batch with the pixels each sample's loss uses.
#[derive(Debug, Clone)]
pub struct Batch {
    /// `[B, 6, R, R]`.
    pub input: Tensor<4>,
    /// Class index of each sample.
    pub class: Vec<usize>,
    /// Ground-truth rotations `[B, 3, 3]`.
    pub r_gt: Tensor<3>,
    /// Ground-truth translations `[B, 3]` (normalised).
    pub t_gt: Tensor<2>,
    /// Chosen output pixels per sample `[B, S]` (padding repeats pixel 0 with weight 0).
    pub pixels: Tensor<2, Int>,
    /// 1 for a chosen valid pixel, 0 for padding, `[B, S]`.
    pub weights: Tensor<2>,
}

impl Batch {
    /// Stacks `samples` and picks at most `max_pixels` valid pixels per sample, evenly spread
    /// over the valid ones (every k-th, deterministic). With fewer than `min_valid` valid pixels
    /// all output pixels are used, as the reference does at inference time.
    pub fn new(
        samples: &[&Sample],
        class_of: impl Fn(u32) -> usize,
        max_pixels: usize,
        device: &Device,
    ) -> Batch {
        let b = samples.len();
        let r = samples.first().map_or(0, |s| s.resolution);
        let mut input = Vec::with_capacity(b * 6 * r * r);
        let mut r_gt = Vec::with_capacity(b * 9);
        let mut t_gt = Vec::with_capacity(b * 3);
        let mut pixels = Vec::with_capacity(b * max_pixels);
        let mut weights = Vec::with_capacity(b * max_pixels);
        let mut class = Vec::with_capacity(b);
        for s in samples {
            input.extend_from_slice(&s.input);
            for i in 0..3 {
                for j in 0..3 {
                    r_gt.push(s.r_m2c[(i, j)]);
                }
            }
            t_gt.extend_from_slice(s.t_norm.as_slice());
            class.push(class_of(s.obj_id));
            let valid = valid_output_pixels(s);
            let chosen = spread(&valid, max_pixels);
            for k in 0..max_pixels {
                match chosen.get(k) {
                    Some(&p) => {
                        pixels.push(p as i64);
                        weights.push(1.0f32);
                    }
                    None => {
                        pixels.push(0);
                        weights.push(0.0);
                    }
                }
            }
        }
        Batch {
            input: Tensor::from_data(TensorData::new(input, [b, 6, r, r]), device),
            class,
            r_gt: Tensor::from_data(TensorData::new(r_gt, [b, 3, 3]), device),
            t_gt: Tensor::from_data(TensorData::new(t_gt, [b, 3]), device),
            pixels: Tensor::from_data(TensorData::new(pixels, [b, max_pixels]), device),
            weights: Tensor::from_data(TensorData::new(weights, [b, max_pixels]), device),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.class.len()
    }

    /// True for an empty batch.
    pub fn is_empty(&self) -> bool {
        self.class.is_empty()
    }
}

/// At most `k` elements of `valid`, evenly spread (every ⌈n/k⌉-th when there are more).
fn spread(valid: &[usize], k: usize) -> Vec<usize> {
    if valid.len() <= k {
        return valid.to_vec();
    }
    (0..k).map(|i| valid[i * valid.len() / k]).collect()
}

/// Selects, for each sample, the class slice `class[b]` of a `[B, C·k, H, W]` head output and the
/// pixels `[B, S]`, giving `[B, S, k]`.
fn gather_head(head: Tensor<4>, k: usize, class: &[usize], pixels: &Tensor<2, Int>) -> Tensor<3> {
    let [b, ck, h, w] = head.dims();
    let c = ck / k;
    let device = head.device();
    let [_, s] = pixels.dims();
    let class_idx: Vec<i64> = class
        .iter()
        .flat_map(|&ci| std::iter::repeat_n(ci as i64, k * h * w))
        .collect();
    let class_idx =
        Tensor::<4, Int>::from_data(TensorData::new(class_idx, [b, 1, k, h * w]), &device);
    let per_class = head
        .reshape([b, c, k, h * w])
        .gather(1, class_idx)
        .reshape([b, k, h * w]);
    let pix = pixels.clone().unsqueeze_dim::<3>(1).expand([b, k, s]);
    per_class.gather(2, pix).swap_dims(1, 2)
}

/// The predicted pose and confidence of every chosen pixel, for each sample's own class.
pub fn gather_prediction(output: &XyzNetOutput, batch: &Batch) -> PosePrediction {
    let [b, s] = batch.pixels.dims();
    PosePrediction {
        quaternion: gather_head(output.quaternion.clone(), 4, &batch.class, &batch.pixels),
        translation: gather_head(output.translation.clone(), 3, &batch.class, &batch.pixels),
        confidence: gather_head(output.confidence.clone(), 1, &batch.class, &batch.pixels)
            .reshape([b, s]),
    }
}

/// A synthetic crop for benchmarks and backend checks: a disc of xyz points (radius 0.4 of
/// the crop, a wavy depth that depends on `seed`) with a striped colour, object id 1, and a
/// ground-truth rotation of 0.3·`seed` rad about z. It exercises the whole network and loss
/// graph without any data on disk.
///
/// # Examples
///
/// ```
/// let s = gpsym::train::synthetic_crop(32, 2);
/// assert_eq!(s.input.len(), 6 * 32 * 32);
/// assert!(s.mask.iter().filter(|&&m| m > 0.0).count() > 400);
/// ```
pub fn synthetic_crop(resolution: usize, seed: u32) -> Sample {
    let r = resolution;
    let mut input = vec![0.0f32; 6 * r * r];
    let mut mask = vec![0.0f32; r * r];
    for v in 0..r {
        for u in 0..r {
            let (x, y) = (u as f32 / r as f32 - 0.5, v as f32 / r as f32 - 0.5);
            if x * x + y * y < 0.16 {
                let i = v * r + u;
                mask[i] = 1.0;
                input[i] = x;
                input[r * r + i] = y;
                input[2 * r * r + i] = 0.1 * (x * 5.0 + seed as f32).cos();
                for c in 3..6 {
                    input[c * r * r + i] = ((u * (c + 1) + v) % 5) as f32 / 5.0 - 0.4;
                }
            }
        }
    }
    let angle = 0.3 * seed as f32;
    Sample {
        obj_id: 1,
        input,
        mask,
        resolution: r,
        r_m2c: *nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), angle).matrix(),
        t_norm: nalgebra::Vector3::new(0.0, 0.0, 0.05),
        r_n_m: 0.1,
        centre_m: nalgebra::Vector3::new(0.0, 0.0, 0.7),
        scene_id: 0,
        im_id: seed,
        gt_index: 0,
        window: [0, 0, r],
    }
}
