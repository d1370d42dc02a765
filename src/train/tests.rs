use std::path::Path;

use approx::assert_relative_eq;
use burn::prelude::*;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};

use super::*;
use crate::report::{ReportOptions, analyze_file};

const R_N_M: f64 = 0.1;

fn asset(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(name)
}

/// (object model, symmetry set) of a bundled toy.
fn toy(name: &str) -> (ObjectModel, crate::symmetry::SymmetrySet, f64) {
    let analysed = analyze_file(&asset(name), &ReportOptions::default()).expect("toy analyses");
    let to_m = analysed.report.unit.to_mm() / 1000.0;
    let set = analysed.symmetry.set.clone();
    (ObjectModel::from_analysed(1, &analysed, 256), set, to_m)
}

fn random_rotation(rng: &mut impl Rng) -> UnitQuaternion<f64> {
    let q = nalgebra::Quaternion::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    UnitQuaternion::from_quaternion(q)
}

/// Distances (normalised units) of predicted poses `preds` to the ground truth `gt`.
fn distances_of(
    kind: LossKind,
    object: &ObjectModel,
    gt: &Isometry3<f64>,
    preds: &[Isometry3<f64>],
) -> Vec<f32> {
    let device = Device::flex();
    let targets = LossTargets::from_object(
        &object.gp_normalised(R_N_M),
        object.metric(),
        &object.points_normalised(R_N_M, 256),
        &device,
    )
    .with_group(
        object
            .group_distance_m
            .as_ref()
            .map(|g| GroupTargets::from_distance(&g.scaled(1.0 / R_N_M), &device)),
    )
    .with_certified_loss(object.certified_loss());
    let s = preds.len();
    let mut q = Vec::new();
    let mut t = Vec::new();
    for p in preds {
        let r = p.rotation;
        q.extend([r.w as f32, r.i as f32, r.j as f32, r.k as f32]);
        t.extend((p.translation.vector / R_N_M).iter().map(|x| *x as f32));
    }
    let prediction = PosePrediction {
        quaternion: Tensor::from_data(TensorData::new(q, [1, s, 4]), &device),
        translation: Tensor::from_data(TensorData::new(t, [1, s, 3]), &device),
        confidence: Tensor::ones([1, s], &device),
    };
    let m = gt.rotation.to_rotation_matrix();
    let r_gt: Vec<f32> = (0..9).map(|i| m[(i / 3, i % 3)] as f32).collect();
    let t_gt: Vec<f32> = (gt.translation.vector / R_N_M)
        .iter()
        .map(|x| *x as f32)
        .collect();
    let d = pose_distance(
        kind,
        &targets,
        &prediction,
        Tensor::from_data(TensorData::new(r_gt, [1, 3, 3]), &device),
        Tensor::from_data(TensorData::new(t_gt, [1, 3]), &device),
    );
    d.into_data().try_into_vec::<f32>().expect("f32 data")
}

/// The ground truth composed with a model-frame symmetry x ↦ R_S (x − c) + c.
fn compose(gt: &Isometry3<f64>, s: &UnitQuaternion<f64>, centre_m: &Point3<f64>) -> Isometry3<f64> {
    let about_centre = Isometry3::from_parts(
        Translation3::from(centre_m.coords - s * centre_m.coords),
        *s,
    );
    gt * about_centre
}

fn symmetric_rotations(
    set: &crate::symmetry::SymmetrySet,
    rng: &mut impl Rng,
) -> Vec<UnitQuaternion<f64>> {
    let mut out = set.discrete.clone();
    if let Some(axis) = set.continuous_axis {
        for d in set.discrete.clone() {
            for _ in 0..4 {
                let angle = rng.random_range(0.0..std::f64::consts::TAU);
                out.push(UnitQuaternion::from_axis_angle(&axis, angle) * d);
            }
        }
    }
    out
}

/// A random ground truth of `object`, and the loss `kind` below `tol` at that pose composed with
/// every symmetry of `set` (discrete elements, random angles about continuous axes). Returns
/// the ground truth and the rotation centre in metres.
fn assert_zero_at_symmetric_poses(
    kind: LossKind,
    name: &str,
    object: &ObjectModel,
    set: &crate::symmetry::SymmetrySet,
    to_m: f64,
    rng: &mut impl Rng,
    tol: f32,
) -> (Isometry3<f64>, Point3<f64>) {
    let centre_m = Point3::from(set.center.coords * to_m);
    let gt = Isometry3::from_parts(Translation3::new(0.05, -0.02, 0.7), random_rotation(rng));
    let sym = symmetric_rotations(set, rng);
    let preds: Vec<Isometry3<f64>> = sym.iter().map(|s| compose(&gt, s, &centre_m)).collect();
    let d = distances_of(kind, object, &gt, &preds);
    for (s, d) in sym.iter().zip(&d) {
        assert!(*d < tol, "{name}: {kind:?} {d} at the symmetric pose {s:?}");
    }
    (gt, centre_m)
}

#[test]
fn amgpd_loss_is_zero_at_every_symmetric_pose_and_positive_elsewhere() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    for name in [
        "cube.ply",
        "square_pyramid.ply",
        "cylinder.ply",
        "cone.ply",
        "asymmetric.ply",
    ] {
        let (object, set, to_m) = toy(name);
        let (gt, centre_m) = assert_zero_at_symmetric_poses(
            LossKind::Amgpd,
            name,
            &object,
            &set,
            to_m,
            &mut rng,
            2e-4,
        );
        // Rotations far from the symmetry set give a clearly positive loss.
        let mut far = Vec::new();
        while far.len() < 20 {
            let r = random_rotation(&mut rng);
            if set.distance_rad(&r) > 20f64.to_radians() {
                far.push(compose(&gt, &r, &centre_m));
            }
        }
        let d = distances_of(LossKind::Amgpd, &object, &gt, &far);
        assert!(d.iter().all(|x| *x > 1e-2), "{name}: {d:?}");
    }
}

#[test]
fn gsd_loss_is_zero_at_every_symmetric_pose_and_equals_the_library_gsd() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(11);
    for name in [
        "cube.ply",
        "square_pyramid.ply",
        "cylinder.ply",
        "cone.ply",
        "sphere.ply",
        "asymmetric.ply",
    ] {
        let (object, set, to_m) = toy(name);
        let group = object.group_distance_m.clone().expect("group distance");
        let (gt, _) = assert_zero_at_symmetric_poses(
            LossKind::Gsd,
            name,
            &object,
            &set,
            to_m,
            &mut rng,
            2e-3,
        );
        // Random poses: the tensor loss is the library's GSD (normalised units, f32).
        let preds: Vec<Isometry3<f64>> = (0..20)
            .map(|_| {
                let t = Translation3::new(
                    rng.random_range(-0.02..0.02),
                    rng.random_range(-0.02..0.02),
                    0.7 + rng.random_range(-0.02..0.02),
                );
                Isometry3::from_parts(t, random_rotation(&mut rng))
            })
            .collect();
        let d = distances_of(LossKind::Gsd, &object, &gt, &preds);
        for (p, d) in preds.iter().zip(&d) {
            let expect = group.distance(&gt, p) / R_N_M;
            assert!(
                (*d as f64 - expect).abs() < 1e-3 * (1.0 + expect),
                "{name}: tensor GSD {d} vs library {expect}"
            );
        }
    }
}

/// `--loss certified` trains each object with the distance its certificate names: its own
/// A(M)GPD when that certificate holds, GSD when the certificate fell back to it (the
/// icosahedron, issue 10; tests/it/symmetry_study.rs certifies it), when it does not hold, and
/// when the object has none. (`tests/it/train.rs` certifies a real object from the CLI.)
#[test]
fn certified_loss_is_the_objects_certified_amgpd_or_gsd() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
    let (plain, _, _) = toy("square_pyramid.ply");
    use crate::report::{CertifiedMetric, Construction};
    let certificate = |metric: CertifiedMetric, valid: bool| crate::report::Certificate {
        metric,
        construction: Construction::PaperGp,
        samples: 100_000,
        covering_radius_deg: 1.0,
        minima: 4,
        incorrect_minima: usize::from(!valid),
        missed_symmetries: 0,
        valid,
        rejected: Vec::new(),
    };
    let cases = [
        (None, None, LossKind::Gsd),
        (
            Some(certificate(CertifiedMetric::Mgpd, true)),
            Some(LossKind::Amgpd),
            LossKind::Amgpd,
        ),
        (
            Some(certificate(CertifiedMetric::Gsd, true)),
            Some(LossKind::Gsd),
            LossKind::Gsd,
        ),
        (
            Some(certificate(CertifiedMetric::Mgpd, false)),
            Some(LossKind::Gsd),
            LossKind::Gsd,
        ),
    ];
    let gt = Isometry3::from_parts(
        Translation3::new(0.01, -0.02, 0.7),
        random_rotation(&mut rng),
    );
    let preds: Vec<Isometry3<f64>> = (0..8)
        .map(|_| Isometry3::from_parts(gt.translation, random_rotation(&mut rng)))
        .collect();
    for (c, chosen, used) in cases {
        let object = ObjectModel {
            certificate: c.clone(),
            ..plain.clone()
        };
        assert_eq!(object.certified_loss(), chosen, "{c:?}");
        let certified = distances_of(LossKind::Certified, &object, &gt, &preds);
        assert_eq!(certified, distances_of(used, &object, &gt, &preds), "{c:?}");
    }
    // The pyramid's MGPD and its GSD differ off the symmetric poses: the choice matters.
    assert_ne!(
        distances_of(LossKind::Amgpd, &plain, &gt, &preds),
        distances_of(LossKind::Gsd, &plain, &gt, &preds)
    );
}

#[test]
fn adds_loss_is_zero_at_symmetric_poses_and_add_is_not() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
    let (object, set, to_m) = toy("cube.ply");
    let centre_m = Point3::from(set.center.coords * to_m);
    let gt = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.8), random_rotation(&mut rng));
    let quarter = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    let pred = compose(&gt, &quarter, &centre_m);
    // ADD-S on 256 surface points is only near zero (the sample itself is not symmetric: what
    // remains is the sample spacing), ADD sees the full quarter turn.
    let adds = distances_of(LossKind::Adds, &object, &gt, &[pred])[0];
    let add = distances_of(LossKind::Add, &object, &gt, &[pred])[0];
    let adds_at_gt = distances_of(LossKind::Adds, &object, &gt, &[gt])[0];
    assert!(adds_at_gt < 1e-4, "ADD-S at the ground truth {adds_at_gt}");
    assert!(adds < 0.25 * add, "ADD-S {adds} vs ADD {add}");
    assert!(add > 0.2, "ADD {add}");
}

#[test]
fn quaternion_to_matrix_matches_nalgebra() {
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
    let device = Device::flex();
    for _ in 0..10 {
        let q = random_rotation(&mut rng);
        // Unnormalised input: the conversion normalises.
        let raw = [q.w * 2.5, q.i * 2.5, q.j * 2.5, q.k * 2.5].map(|x| x as f32);
        let m = quaternion_to_matrix(Tensor::from_data(
            TensorData::new(raw.to_vec(), [1, 1, 4]),
            &device,
        ));
        let m = m.into_data().try_into_vec::<f32>().expect("f32");
        let want = q.to_rotation_matrix();
        for i in 0..9 {
            assert_relative_eq!(m[i] as f64, want[(i / 3, i % 3)], epsilon = 1e-5);
        }
    }
}

/// The loss targets of `object` for the gradient checks (64 model points, with its group).
fn gradient_targets(object: &ObjectModel, device: &Device) -> LossTargets {
    LossTargets::from_object(
        &object.gp_normalised(R_N_M),
        object.metric(),
        &object.points_normalised(R_N_M, 64),
        device,
    )
    .with_group(
        object
            .group_distance_m
            .as_ref()
            .map(|g| GroupTargets::from_distance(&g.scaled(1.0 / R_N_M), device)),
    )
}

/// The distance `kind` of the pose given by the raw prediction parameters `p` (quaternion, then
/// translation) to the identity pose, `[1]`.
fn distance_of_params(
    kind: LossKind,
    p: Tensor<1>,
    targets: &LossTargets,
    device: &Device,
) -> Tensor<1> {
    let prediction = PosePrediction {
        quaternion: p.clone().narrow(0, 0, 4).reshape([1, 1, 4]),
        translation: p.narrow(0, 4, 3).reshape([1, 1, 3]),
        confidence: Tensor::ones([1, 1], device),
    };
    let eye = TensorData::new(
        vec![1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        [1, 3, 3],
    );
    pose_distance(
        kind,
        targets,
        &prediction,
        Tensor::from_data(eye, device),
        Tensor::from_data(TensorData::new(vec![0.0f32; 3], [1, 3]), device),
    )
    .reshape([1])
}

/// Autodiff gradients of `kind` equal central finite differences at a generic pose (away from
/// the min/max switching points of the GP distance and of the group minimum).
fn check_gradients_match_finite_differences(kind: LossKind, names: &[&str]) {
    let params = [0.9f32, 0.3, -0.2, 0.25, 0.1, -0.05, 0.08];
    for name in names {
        let (object, _, _) = toy(name);
        let ad = Device::flex().autodiff();
        let p = Tensor::<1>::from_data(TensorData::new(params.to_vec(), [7]), &ad).require_grad();
        let d = distance_of_params(kind, p.clone(), &gradient_targets(&object, &ad), &ad);
        let grads = d.sum().backward();
        let g = p.grad(&grads).expect("gradient of the parameters");
        let g = g.into_data().try_into_vec::<f32>().expect("f32");

        let plain = Device::flex();
        let targets = gradient_targets(&object, &plain);
        let f = |x: [f32; 7]| {
            let p = Tensor::<1>::from_data(TensorData::new(x.to_vec(), [7]), &plain);
            distance_of_params(kind, p, &targets, &plain).into_scalar::<f32>()
        };
        let eps = 1e-3f32;
        for i in 0..7 {
            let mut up = params;
            let mut down = params;
            up[i] += eps;
            down[i] -= eps;
            let fd = (f(up) - f(down)) / (2.0 * eps);
            assert!(
                (fd - g[i]).abs() <= 2e-3 + 2e-2 * fd.abs(),
                "{kind:?} on {name}: d/dp{i}: autodiff {} vs finite difference {fd}",
                g[i]
            );
        }
    }
}

#[test]
fn amgpd_gradients_match_finite_differences() {
    check_gradients_match_finite_differences(
        LossKind::Amgpd,
        &["square_pyramid.ply", "asymmetric.ply"],
    );
}

/// The GSD loss's closed form for continuous axes (a square root of an amplitude) and its group
/// maximum differentiate like the function they compute.
#[test]
fn gsd_gradients_match_finite_differences() {
    check_gradients_match_finite_differences(
        LossKind::Gsd,
        &[
            "square_pyramid.ply",
            "cube.ply",
            "cone.ply",
            "cylinder.ply",
            "asymmetric.ply",
        ],
    );
}

#[test]
fn confidence_weighting_ignores_padding_and_rewards_confidence() {
    let device = Device::flex();
    let d = Tensor::<2>::from_data(TensorData::new(vec![0.5f32, 0.1, 9.0], [1, 3]), &device);
    let c = Tensor::<2>::from_data(TensorData::new(vec![0.5f32, 1.0, 0.5], [1, 3]), &device);
    let w = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 1.0, 0.0], [1, 3]), &device);
    let l = confidence_weighted(d, c, w, 0.01).into_scalar::<f32>();
    let want = ((0.5 * 0.5 - 0.01 * 0.5f32.ln()) + 0.1) / 2.0;
    assert_relative_eq!(l, want, epsilon = 1e-6);
}

#[test]
fn small_network_shapes_follow_the_layer_table() {
    let device = Device::flex();
    let net = XyzNetConfig::new(3)
        .with_width_mult(0.125)
        .with_resolution(64)
        .init(&device);
    let input = Tensor::<4>::zeros([2, 6, 64, 64], &device);
    let out = net.forward(input);
    assert_eq!(out.translation.dims(), [2, 9, 16, 16]);
    assert_eq!(out.quaternion.dims(), [2, 12, 16, 16]);
    assert_eq!(out.confidence.dims(), [2, 3, 16, 16]);
}

#[test]
fn learning_rate_warms_up_then_drops_tenfold() {
    let c = TrainConfig::new(LossKind::Amgpd)
        .with_steps(1000)
        .with_learning_rate(0.002);
    assert_relative_eq!(c.learning_rate_at(0), 0.0002, epsilon = 1e-12);
    assert_relative_eq!(c.learning_rate_at(100), 0.002, epsilon = 1e-12);
    assert_relative_eq!(c.learning_rate_at(499), 0.002, epsilon = 1e-12);
    assert_relative_eq!(c.learning_rate_at(500), 0.0002, epsilon = 1e-12);
}

/// The explicit 2× upsampling (used on every backend: wgpu has no bilinear backward) equals
/// burn's bilinear interpolation with `align_corners = false`.
#[test]
fn upsample_bilinear_2x_matches_burn_interpolate() {
    use burn::tensor::module::interpolate;
    use burn::tensor::ops::{InterpolateMode, InterpolateOptions};
    let device = Device::flex();
    let x = Tensor::<4>::random([2, 3, 5, 4], burn::tensor::Distribution::Default, &device);
    let ours = upsample_bilinear_2x(x.clone());
    let theirs = interpolate(
        x,
        InterpolateOptions::new(InterpolateMode::Bilinear)
            .with_align_corners(false)
            .with_output_size([10, 8]),
    );
    assert_eq!(ours.dims(), [2, 3, 10, 8]);
    let diff = (ours - theirs).abs().max().into_scalar::<f32>();
    assert!(diff < 1e-5, "max difference {diff}");
}
