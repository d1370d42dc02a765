//! XYZNet and the ES6D heads (es6d-reference §4.2–4.3), in burn.
//!
//! The layer table is followed literally: a ResNet18-style encoder over the 6-channel RGB-XYZ
//! crop (3×3 downsample convolutions, stride 1 in the last stage), a spatial-information encoding
//! that concatenates the XYZ map and max-pools it globally, and three 1×1 heads (translation
//! offset, quaternion, confidence) with one slice per class. At width multiplier 1 and 30 classes
//! the network has exactly 18,606,448 learnable parameters, as the reference.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::pool::{AvgPool2d, AvgPool2dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};

/// Size of one XYZNet: the number of classes, a channel-width multiplier and the input side.
#[derive(Config, Debug)]
pub struct XyzNetConfig {
    /// Number of object classes (30 for T-LESS, 21 for YCB-V); every head has one slice each.
    pub num_classes: usize,
    /// Multiplies every channel width (1.0 = the paper's network).
    #[config(default = 1.0)]
    pub width_mult: f64,
    /// Side of the square input crop in pixels (128 in the paper); a multiple of 16.
    #[config(default = 128)]
    pub resolution: usize,
}

impl XyzNetConfig {
    /// Channel count `base` scaled by the width multiplier (at least 1).
    fn ch(&self, base: usize) -> usize {
        ((base as f64 * self.width_mult).round() as usize).max(1)
    }

    /// Side of the output maps (the input side / 4).
    pub fn output_side(&self) -> usize {
        self.resolution / 4
    }

    /// Builds the network with freshly initialised weights.
    pub fn init(&self, device: &Device) -> XyzNet {
        let c64 = self.ch(64);
        let c128 = self.ch(128);
        let c256 = self.ch(256);
        let c512 = self.ch(512);
        let c1024 = self.ch(1024);
        let cat = c128 + 2 * c512;
        let out = c1024 + 2 * c512;
        XyzNet {
            conv1: conv(6, c64, 3, 1, false, device),
            bn1: bn(c64, device),
            pool: AvgPool2dConfig::new([3, 3])
                .with_strides([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .with_count_include_pad(true)
                .init(),
            layer1: vec![
                BasicBlock::new(c64, c64, 1, device),
                BasicBlock::new(c64, c64, 1, device),
            ],
            layer2: vec![
                BasicBlock::new(c64, c128, 2, device),
                BasicBlock::new(c128, c128, 1, device),
            ],
            layer3: vec![
                BasicBlock::new(c128, c256, 2, device),
                BasicBlock::new(c256, c256, 1, device),
            ],
            layer4: vec![
                BasicBlock::new(c256, c512, 1, device),
                BasicBlock::new(c512, c512, 1, device),
            ],
            embedding: conv(cat, c1024, 1, 1, true, device),
            embedding_bn: bn(c1024, device),
            point_net: PointNetBranch::new(c1024, self.ch(128), self.ch(256), c512, device),
            translation: Head::new(out, self.ch(640), c256, c128, 3 * self.num_classes, device),
            quaternion: Head::new(out, self.ch(640), c256, c128, 4 * self.num_classes, device),
            confidence: Head::new(out, self.ch(640), c256, c128, self.num_classes, device),
            num_classes: self.num_classes,
        }
    }
}

/// Bilinear 2× upsampling of `[B, C, H, W]` to `[B, C, 2H, 2W]`, `align_corners = false`
/// (the reference's `F.interpolate(…, mode="bilinear")` from the last stage to the output
/// maps). Written with slices and sums because burn's wgpu backend has no bilinear
/// interpolation backward; per axis, output 2i = ¾·x\[i\] + ¼·x\[i−1\] and 2i+1 = ¾·x\[i\] +
/// ¼·x\[i+1\], the edge sample repeated (PyTorch clamps the source index the same way).
pub fn upsample_bilinear_2x(x: Tensor<4>) -> Tensor<4> {
    let up_h = upsample_axis_2x(x, 2);
    upsample_axis_2x(up_h, 3)
}

fn upsample_axis_2x(x: Tensor<4>, dim: usize) -> Tensor<4> {
    let dims = x.dims();
    let n = dims[dim];
    if n == 0 {
        return x;
    }
    if n == 1 {
        // A single sample: both neighbours are the sample itself.
        let mut out_dims = dims;
        out_dims[dim] = 2;
        return Tensor::cat(vec![x.clone(), x], dim).reshape(out_dims);
    }
    let prev = Tensor::cat(
        vec![x.clone().narrow(dim, 0, 1), x.clone().narrow(dim, 0, n - 1)],
        dim,
    );
    let next = Tensor::cat(
        vec![
            x.clone().narrow(dim, 1, n - 1),
            x.clone().narrow(dim, n - 1, 1),
        ],
        dim,
    );
    let centre = x.mul_scalar(0.75);
    let even = centre.clone().add(prev.mul_scalar(0.25));
    let odd = centre.add(next.mul_scalar(0.25));
    let mut out_dims = dims;
    out_dims[dim] = 2 * n;
    Tensor::stack::<5>(vec![even, odd], dim + 1).reshape(out_dims)
}

fn conv(c_in: usize, c_out: usize, k: usize, stride: usize, bias: bool, device: &Device) -> Conv2d {
    let pad = k / 2;
    Conv2dConfig::new([c_in, c_out], [k, k])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(pad, pad, pad, pad))
        .with_bias(bias)
        .init(device)
}

fn bn(c: usize, device: &Device) -> BatchNorm {
    BatchNormConfig::new(c)
        .with_epsilon(1e-5)
        .with_momentum(0.1)
        .init(device)
}

/// torchvision's BasicBlock with ES6D's 3×3 downsample branch.
#[derive(Module, Debug)]
pub struct BasicBlock {
    conv1: Conv2d,
    bn1: BatchNorm,
    conv2: Conv2d,
    bn2: BatchNorm,
    downsample: Option<(Conv2d, BatchNorm)>,
}

impl BasicBlock {
    fn new(c_in: usize, c_out: usize, stride: usize, device: &Device) -> Self {
        let downsample = (c_in != c_out || stride != 1).then(|| {
            (
                conv(c_in, c_out, 3, stride, false, device),
                bn(c_out, device),
            )
        });
        BasicBlock {
            conv1: conv(c_in, c_out, 3, stride, false, device),
            bn1: bn(c_out, device),
            conv2: conv(c_out, c_out, 3, 1, false, device),
            bn2: bn(c_out, device),
            downsample,
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let identity = match &self.downsample {
            Some((conv, bn)) => bn.forward(conv.forward(x.clone())),
            None => x.clone(),
        };
        let y = relu(self.bn1.forward(self.conv1.forward(x)));
        let y = self.bn2.forward(self.conv2.forward(y));
        relu(y + identity)
    }
}

/// The spatial-information encoding: per-pixel features with the XYZ map, and their global max.
#[derive(Module, Debug)]
pub struct PointNetBranch {
    emb: Conv2d,
    emb_bn: BatchNorm,
    conv1: Conv2d,
    bn1: BatchNorm,
    conv2: Conv2d,
    bn2: BatchNorm,
    conv3: Conv2d,
    bn3: BatchNorm,
}

impl PointNetBranch {
    fn new(c_in: usize, c1: usize, c2: usize, c3: usize, device: &Device) -> Self {
        PointNetBranch {
            emb: conv(c_in, c1, 1, 1, true, device),
            emb_bn: bn(c1, device),
            conv1: conv(c1 + 3, c1, 1, 1, true, device),
            bn1: bn(c1, device),
            conv2: conv(c1, c2, 1, 1, true, device),
            bn2: bn(c2, device),
            conv3: conv(c2, c3, 1, 1, true, device),
            bn3: bn(c3, device),
        }
    }

    fn forward(&self, features: Tensor<4>, xyz: Tensor<4>) -> Tensor<4> {
        let emb = relu(self.emb_bn.forward(self.emb.forward(features)));
        let x = Tensor::cat(vec![xyz, emb], 1);
        let x = relu(self.bn1.forward(self.conv1.forward(x)));
        let x = relu(self.bn2.forward(self.conv2.forward(x)));
        let local = self.bn3.forward(self.conv3.forward(x));
        let [b, c, h, w] = local.dims();
        // Max over every pixel, background included, as the reference.
        let global = local.clone().max_dims(&[2, 3]).expand([b, c, h, w]);
        Tensor::cat(vec![local, global], 1)
    }
}

/// One output head: three 1×1 conv + BN + ReLU stages and a 1×1 output conv with bias.
#[derive(Module, Debug)]
pub struct Head {
    conv1: Conv2d,
    bn1: BatchNorm,
    conv2: Conv2d,
    bn2: BatchNorm,
    conv3: Conv2d,
    bn3: BatchNorm,
    out: Conv2d,
}

impl Head {
    fn new(c_in: usize, c1: usize, c2: usize, c3: usize, c_out: usize, device: &Device) -> Self {
        Head {
            conv1: conv(c_in, c1, 1, 1, true, device),
            bn1: bn(c1, device),
            conv2: conv(c1, c2, 1, 1, true, device),
            bn2: bn(c2, device),
            conv3: conv(c2, c3, 1, 1, true, device),
            bn3: bn(c3, device),
            out: conv(c3, c_out, 1, 1, true, device),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let x = relu(self.bn1.forward(self.conv1.forward(x)));
        let x = relu(self.bn2.forward(self.conv2.forward(x)));
        let x = relu(self.bn3.forward(self.conv3.forward(x)));
        self.out.forward(x)
    }
}

/// XYZNet with the ES6D heads. Build it with [`XyzNetConfig::init`].
#[derive(Module, Debug)]
pub struct XyzNet {
    conv1: Conv2d,
    bn1: BatchNorm,
    pool: AvgPool2d,
    layer1: Vec<BasicBlock>,
    layer2: Vec<BasicBlock>,
    layer3: Vec<BasicBlock>,
    layer4: Vec<BasicBlock>,
    embedding: Conv2d,
    embedding_bn: BatchNorm,
    point_net: PointNetBranch,
    translation: Head,
    quaternion: Head,
    confidence: Head,
    num_classes: usize,
}

/// The per-pixel outputs of one forward pass, at a quarter of the input resolution.
#[derive(Debug, Clone)]
pub struct XyzNetOutput {
    /// Translation per pixel and class, `[B, 3·C, H/4, W/4]`: the head's offset plus the pixel's
    /// own (normalised) XYZ, class-major.
    pub translation: Tensor<4>,
    /// Quaternion per pixel and class (w first, not normalised), `[B, 4·C, H/4, W/4]`.
    pub quaternion: Tensor<4>,
    /// Confidence per pixel and class in (0, 1), `[B, C, H/4, W/4]`.
    pub confidence: Tensor<4>,
    /// The XYZ channels of the input at the output resolution (top-left pixel of each 4×4 block).
    pub xyz_small: Tensor<4>,
}

impl XyzNet {
    /// Number of classes the heads predict.
    pub fn num_classes(&self) -> usize {
        self.num_classes
    }

    /// Runs the network on a batch of crops `[B, 6, R, R]` (channels x, y, z, r, g, b).
    pub fn forward(&self, input: Tensor<4>) -> XyzNetOutput {
        let [b, _, h, w] = input.dims();
        let (h4, w4) = (h / 4, w / 4);
        let xyz = input.clone().narrow(1, 0, 3);
        // Nearest 4× downsampling that keeps the top-left pixel of each block (the reference's
        // `[:, :, ::4, ::4]`).
        let xyz_small = xyz
            .reshape([b, 3, h4, 4, w4, 4])
            .narrow(3, 0, 1)
            .narrow(5, 0, 1)
            .reshape([b, 3, h4, w4]);

        let x = relu(self.bn1.forward(self.conv1.forward(input)));
        let mut x = self.pool.forward(x);
        for block in &self.layer1 {
            x = block.forward(x);
        }
        for block in &self.layer2 {
            x = block.forward(x);
        }
        let l2 = x.clone();
        for block in self.layer3.iter().chain(&self.layer4) {
            x = block.forward(x);
        }
        let l4 = x;
        let [_, c4, _, _] = l4.dims();
        let global = l4.clone().mean_dims(&[2, 3]).expand([b, c4, h4, w4]);
        let up = upsample_bilinear_2x(l4);
        let ft1 = self
            .embedding_bn
            .forward(self.embedding.forward(Tensor::cat(vec![l2, up, global], 1)));
        let ft2 = self.point_net.forward(ft1.clone(), xyz_small.clone());
        let features = Tensor::cat(vec![ft1, ft2], 1);

        let offset = self.translation.forward(features.clone());
        let c = self.num_classes;
        let translation = offset
            .reshape([b, c, 3, h4, w4])
            .add(xyz_small.clone().unsqueeze_dim::<5>(1))
            .reshape([b, 3 * c, h4, w4]);
        XyzNetOutput {
            translation,
            quaternion: self.quaternion.forward(features.clone()),
            confidence: sigmoid(self.confidence.forward(features)),
            xyz_small,
        }
    }
}
