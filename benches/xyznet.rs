//! XYZNet speed on the CPU backend (burn-flex): forward time of the full-size network per
//! 128×128 crop at batch 1 and 16, and training throughput of a CPU-sized variant.
//!
//! `cargo bench --features train --bench xyznet`

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use gpsym::gp::GpMetric;
use gpsym::train::{
    Batch, LossKind, LossTargets, Sample, XyzNetConfig, gather_prediction, synthetic_crop,
};

fn forward_full_size(c: &mut Criterion) {
    let device = Device::flex();
    let net = XyzNetConfig::new(30).init(&device).valid();
    let mut group = c.benchmark_group("xyznet_forward_full_size_128");
    group.sample_size(10);
    for batch in [1usize, 16] {
        let input = Tensor::<4>::random(
            [batch, 6, 128, 128],
            burn::tensor::Distribution::Default,
            &device,
        );
        group.throughput(Throughput::Elements(batch as u64));
        group.bench_with_input(BenchmarkId::from_parameter(batch), &batch, |b, _| {
            b.iter(|| {
                let out = net.forward(input.clone());
                // Force execution: read one value back.
                out.confidence.narrow(0, 0, 1).sum().into_scalar::<f32>()
            })
        });
    }
    group.finish();
}

fn train_step_cpu_sized(c: &mut Criterion) {
    let device = Device::flex().autodiff();
    let (batch_size, resolution, width) = (8usize, 64usize, 0.25);
    let mut net = XyzNetConfig::new(1)
        .with_width_mult(width)
        .with_resolution(resolution)
        .init(&device);
    let mut optim = AdamConfig::new().init();
    let gp = vec![
        vec![[0.0f32, 0.0, 0.0]],
        vec![[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]],
        vec![[0.0, 0.0, 0.4]],
    ];
    let pts: Vec<[f32; 3]> = (0..64)
        .map(|i| {
            [
                (i as f32 * 0.1).sin() * 0.5,
                (i as f32 * 0.2).cos() * 0.5,
                0.0,
            ]
        })
        .collect();
    let targets = LossTargets::from_object(&gp, GpMetric::Agpd, &pts, &device);
    let samples: Vec<Sample> = (0..batch_size as u32)
        .map(|i| synthetic_crop(resolution, i))
        .collect();
    let refs: Vec<&Sample> = samples.iter().collect();
    let batch = Batch::new(&refs, |_| 0, 64, &device);
    let mut group = c.benchmark_group("xyznet_train_step_w0.25_64px");
    group.sample_size(10);
    group.throughput(Throughput::Elements(batch_size as u64));
    group.bench_function(BenchmarkId::from_parameter(batch_size), |b| {
        b.iter(|| {
            let out = net.forward(batch.input.clone());
            let pred = gather_prediction(&out, &batch);
            let d = gpsym::train::pose_distance(
                LossKind::Amgpd,
                &targets,
                &pred,
                batch.r_gt.clone(),
                batch.t_gt.clone(),
            );
            let loss =
                gpsym::train::confidence_weighted(d, pred.confidence, batch.weights.clone(), 0.01)
                    .mean();
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = optim.step(1e-3, net.clone(), grads);
        })
    });
    group.finish();
}

criterion_group!(benches, forward_full_size, train_step_cpu_sized);
criterion_main!(benches);
