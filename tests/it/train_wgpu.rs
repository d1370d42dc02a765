//! The wgpu backend runs the same training code as the CPU backend (feature `wgpu`). On a
//! machine without a GPU this runs on Mesa's lavapipe (software Vulkan), which `.ci/run`
//! installs, or on Mesa's software OpenGL.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use gpsym::gp::GpMetric;
use gpsym::train::{
    BackendKind, Batch, LossKind, LossTargets, Sample, XyzNetConfig, confidence_weighted,
    gather_prediction, pose_distance, synthetic_crop,
};

fn targets(device: &Device) -> LossTargets {
    let gp = vec![
        vec![[0.0f32, 0.0, 0.0]],
        vec![[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]],
        vec![[0.0, 0.0, 0.4]],
    ];
    LossTargets::from_object(&gp, GpMetric::Mgpd, &[[0.1, 0.2, 0.3]], device)
}

/// Loss of one forward pass and three Adam steps on `device`, starting from `net`.
fn run(net: gpsym::train::XyzNet, device: &Device) -> (f32, Vec<f32>) {
    let device = device.clone().autodiff();
    let mut net = net.to_device(&device).train();
    let samples: Vec<Sample> = (0..4).map(|i| synthetic_crop(32, i)).collect();
    let refs: Vec<&Sample> = samples.iter().collect();
    let batch = Batch::new(&refs, |_| 0, 16, &device);
    let t = targets(&device);
    let mut optim = AdamConfig::new().init();
    let mut losses = Vec::new();
    let mut first_conf = 0.0;
    for step in 0..4 {
        let out = net.forward(batch.input.clone());
        if step == 0 {
            first_conf = out.confidence.clone().mean().into_scalar::<f32>();
        }
        let pred = gather_prediction(&out, &batch);
        let d = pose_distance(
            LossKind::Amgpd,
            &t,
            &pred,
            batch.r_gt.clone(),
            batch.t_gt.clone(),
        );
        let loss = confidence_weighted(d, pred.confidence, batch.weights.clone(), 0.01).mean();
        losses.push(loss.clone().into_scalar::<f32>());
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(1e-3, net, grads);
    }
    (first_conf, losses)
}

#[test]
fn wgpu_trains_like_the_cpu_backend() {
    let cpu = BackendKind::Cpu.device().expect("cpu device");
    let gpu = BackendKind::Wgpu.device().expect("wgpu device");
    cpu.seed(3);
    let net = XyzNetConfig::new(1)
        .with_width_mult(0.0625)
        .with_resolution(32)
        .init(&cpu);
    let (conf_cpu, loss_cpu) = run(net.clone(), &cpu);
    let (conf_gpu, loss_gpu) = run(net, &gpu);
    // Same weights, same data: the same forward pass and the same first steps.
    assert!(
        (conf_cpu - conf_gpu).abs() < 1e-3,
        "{conf_cpu} vs {conf_gpu}"
    );
    // The first loss (forward only) and the second (after one Adam step) agree to float
    // rounding. From the second update on they drift apart by a few per cent: Adam's first
    // steps are ≈ lr · sign(g), so weights whose gradients are at rounding level move by ±lr
    // differently on the two backends (measured on lavapipe: 1.7 % at step 2).
    for (i, (a, b)) in loss_cpu.iter().zip(&loss_gpu).enumerate() {
        assert!(a.is_finite() && b.is_finite());
        let tol = if i < 2 { 1e-3 } else { 5e-2 };
        assert!(
            (a - b).abs() <= tol * a.abs().max(1e-3),
            "step {i}: cpu {loss_cpu:?} vs wgpu {loss_gpu:?}"
        );
    }
    assert!(loss_gpu[3] < loss_gpu[0], "wgpu losses {loss_gpu:?}");
}
