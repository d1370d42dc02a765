//! Training-time augmentation as the reference does it on T-LESS (es6d-reference §5.1): per-pixel
//! xyz noise U(±0.01 m) re-masked, a per-sample translation shift U(±0.03 m) added to both the
//! xyz map and t, and ColorJitter(0.2, 0.2, 0.2, 0.05). No geometric augmentation.

use super::{Crop, IMAGENET_MEAN, IMAGENET_STD};
use rand::Rng;

/// Augmentation strengths; zero disables a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AugmentOptions {
    /// Half-width of the per-pixel, per-axis xyz noise (m).
    pub xyz_noise_m: f64,
    /// Half-width of the per-sample, per-axis translation shift (m).
    pub shift_m: f64,
    /// Brightness factor range 1 ± this.
    pub brightness: f64,
    /// Contrast factor range 1 ± this.
    pub contrast: f64,
    /// Saturation factor range 1 ± this.
    pub saturation: f64,
    /// Hue shift range ± this (fraction of a full turn, ≤ 0.5).
    pub hue: f64,
}

impl Default for AugmentOptions {
    fn default() -> Self {
        AugmentOptions {
            xyz_noise_m: 0.01,
            shift_m: 0.03,
            brightness: 0.2,
            contrast: 0.2,
            saturation: 0.2,
            hue: 0.05,
        }
    }
}

fn factor(rng: &mut impl Rng, a: f64) -> f32 {
    if a > 0.0 {
        rng.random_range((1.0 - a).max(0.0)..=1.0 + a) as f32
    } else {
        1.0
    }
}

/// Augments a crop in place. Masked pixels get noise and the shift; background stays 0, the mask
/// and the rotation are unchanged; `t_norm` moves with the shift so (xyz, t) stay consistent.
pub fn augment(crop: &mut Crop, rng: &mut impl Rng, opts: &AugmentOptions) {
    let n = crop.resolution * crop.resolution;
    let r_n = crop.r_n_m;
    let shift: [f32; 3] = if opts.shift_m > 0.0 {
        std::array::from_fn(|_| (rng.random_range(-opts.shift_m..=opts.shift_m) / r_n) as f32)
    } else {
        [0.0; 3]
    };
    let noise = (opts.xyz_noise_m / r_n) as f32;
    for k in 0..n {
        if crop.mask[k] <= 0.5 {
            continue;
        }
        for (c, s) in shift.iter().enumerate() {
            let e = if noise > 0.0 {
                rng.random_range(-noise..=noise)
            } else {
                0.0
            };
            crop.input[c * n + k] += s + e;
        }
    }
    for (c, s) in shift.iter().enumerate() {
        crop.t_norm[c] += s;
    }
    colour_jitter(crop, rng, opts);
}

/// ColorJitter on the normalised RGB channels: undo the ImageNet normalisation, jitter in 0–1,
/// clamp, normalise again. Brightness, contrast, saturation, hue in that order.
fn colour_jitter(crop: &mut Crop, rng: &mut impl Rng, opts: &AugmentOptions) {
    let n = crop.resolution * crop.resolution;
    let b = factor(rng, opts.brightness);
    let c = factor(rng, opts.contrast);
    let s = factor(rng, opts.saturation);
    let h = if opts.hue > 0.0 {
        rng.random_range(-opts.hue.min(0.5)..=opts.hue.min(0.5)) as f32
    } else {
        0.0
    };
    let mut px: Vec<[f32; 3]> = (0..n)
        .map(|k| {
            std::array::from_fn(|ch| {
                let v = crop.input[(3 + ch) * n + k];
                (v * IMAGENET_STD[ch] + IMAGENET_MEAN[ch]).clamp(0.0, 1.0)
            })
        })
        .collect();
    let gray = |p: &[f32; 3]| 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
    for p in px.iter_mut() {
        *p = p.map(|v| (v * b).clamp(0.0, 1.0));
    }
    let mean_gray = px.iter().map(gray).sum::<f32>() / n.max(1) as f32;
    for p in px.iter_mut() {
        *p = p.map(|v| (mean_gray + c * (v - mean_gray)).clamp(0.0, 1.0));
        let g = gray(p);
        *p = p.map(|v| (g + s * (v - g)).clamp(0.0, 1.0));
        if h != 0.0 {
            *p = hue_shift(*p, h);
        }
    }
    for (k, p) in px.iter().enumerate() {
        for ch in 0..3 {
            crop.input[(3 + ch) * n + k] = (p[ch] - IMAGENET_MEAN[ch]) / IMAGENET_STD[ch];
        }
    }
}

/// Rotates the hue of an RGB colour (0–1) by `h` turns through HSV.
fn hue_shift(p: [f32; 3], h: f32) -> [f32; 3] {
    let max = p[0].max(p[1]).max(p[2]);
    let min = p[0].min(p[1]).min(p[2]);
    let d = max - min;
    if d <= 0.0 {
        return p;
    }
    let hue = if max == p[0] {
        ((p[1] - p[2]) / d).rem_euclid(6.0)
    } else if max == p[1] {
        (p[2] - p[0]) / d + 2.0
    } else {
        (p[0] - p[1]) / d + 4.0
    } / 6.0;
    let hue = (hue + h).rem_euclid(1.0) * 6.0;
    let (v, sat) = (max, d / max);
    let f = hue - hue.floor();
    let (a, b, c) = (
        v * (1.0 - sat),
        v * (1.0 - sat * f),
        v * (1.0 - sat * (1.0 - f)),
    );
    match hue.floor() as i32 {
        0 => [v, c, a],
        1 => [b, v, a],
        2 => [a, v, c],
        3 => [a, b, v],
        4 => [c, a, v],
        _ => [v, a, b],
    }
}

#[cfg(test)]
pub(super) fn hue_shift_for_test(p: [f32; 3], h: f32) -> [f32; 3] {
    hue_shift(p, h)
}
