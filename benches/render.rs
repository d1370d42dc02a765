//! One 640 × 480 frame of T-LESS obj 27 (7 490 faces) and obj 1 (84 260 faces) at 700 mm, with
//! shading, a checker texture, a noise background and depth and colour noise, and without the
//! noise on a uniform background.

mod data;

use criterion::{Criterion, criterion_group, criterion_main};
use data::tless;
use gpsym::render::{Appearance, Background, Camera, RenderObject, RenderOptions, render};
use nalgebra::{Rotation3, Vector3};

fn bench_render(c: &mut Criterion) {
    let cam = Camera::primesense_640x480();
    let opts = RenderOptions {
        background: Background::Noise {
            cell_px: 16,
            seed: 1,
        },
        depth_noise_sigma_mm: 1.0,
        rgb_noise_sigma: 2.0,
        ..Default::default()
    };
    for id in [27, 1] {
        let mesh = tless(id);
        let obj = RenderObject {
            mesh: &mesh,
            r_m2c: *Rotation3::from_euler_angles(0.5, -0.3, 1.0).matrix(),
            t_m2c_mm: Vector3::new(0.0, 0.0, 700.0),
            mesh_to_mm: 1.0,
            appearance: Appearance::Checker {
                a: [200, 40, 40],
                b: [40, 40, 200],
                cell_mm: 10.0,
            },
        };
        let name = format!(
            "render 640x480 tless obj {id} ({} faces)",
            mesh.faces().len()
        );
        c.bench_function(&name, |b| {
            b.iter(|| render(std::slice::from_ref(&obj), &cam, &opts).unwrap())
        });
        // The same without noise, on a uniform background: the rasteriser and shading alone.
        let plain = RenderOptions::default();
        c.bench_function(&format!("{name}, no noise"), |b| {
            b.iter(|| render(std::slice::from_ref(&obj), &cam, &plain).unwrap())
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench_render
}
criterion_main!(benches);
