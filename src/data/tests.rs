use super::*;
use crate::bop::SceneWriter;
use crate::bop::scene::{SceneImage, SceneObject};
use crate::mesh::Mesh;
use crate::mesh::shapes::icosphere;
use crate::render::{Appearance, Camera, RenderObject, RenderOptions, posed_triangles, render};
use approx::assert_relative_eq;
use nalgebra::Point3;
use proptest::prelude::*;
use rand::SeedableRng;

const DEPTH_SCALE: f64 = 0.1;

fn record(cam: &Camera, t_mm: Vector3<f64>) -> (ImageRecord, GtRecord) {
    let gt = GtRecord {
        gt_index: 0,
        obj_id: 7,
        r_m2c: Matrix3::identity(),
        t_m2c_mm: t_mm,
        bbox_visib: [0; 4],
        visib_fract: 1.0,
        px_count_visib: 0,
    };
    let rec = ImageRecord {
        scene_id: 0,
        im_id: 0,
        cam_k: cam.k(),
        depth_scale: DEPTH_SCALE,
        gts: vec![gt.clone()],
        scene_dir: "unused".into(),
    };
    (rec, gt)
}

/// A rendered sphere as a BOP frame (depth quantised to 0.1 mm) with its visible mask.
fn sphere_frame(mesh: &Mesh, t_mm: Vector3<f64>) -> (Frame, Vec<bool>, Camera) {
    let cam = Camera::primesense_640x480();
    let obj = RenderObject {
        mesh,
        r_m2c: Matrix3::identity(),
        t_m2c_mm: t_mm,
        mesh_to_mm: 1.0,
        appearance: Appearance::Plain([180, 120, 60]),
    };
    let img = render(&[obj], &cam, &RenderOptions::default()).unwrap();
    let frame = Frame {
        rgb: img.rgb.clone(),
        depth_raw: img
            .depth_mm
            .iter()
            .map(|&d| (d as f64 / DEPTH_SCALE).round() as u16)
            .collect(),
        width: cam.width,
        height: cam.height,
    };
    (frame, img.mask_of(0), cam)
}

#[test]
fn crop_points_lie_on_the_posed_mesh_and_t_round_trips() {
    let mesh = icosphere(40.0, 3);
    let t = Vector3::new(25.0, -10.0, 650.0);
    let (frame, mask, cam) = sphere_frame(&mesh, t);
    let (rec, gt) = record(&cam, t);
    let crop = prepare_crop(&frame, &mask, &rec, &gt, &CropOptions::default()).unwrap();
    assert_eq!(crop.input.len(), 6 * 128 * 128);
    assert_relative_eq!(crop.t_m2c_m(), t * 0.001, epsilon = 1e-6);
    let obj = RenderObject {
        mesh: &mesh,
        r_m2c: Matrix3::identity(),
        t_m2c_mm: t,
        mesh_to_mm: 1.0,
        appearance: Appearance::Plain([0; 3]),
    };
    let tris = posed_triangles(&obj);
    let pts = crop.points_m();
    assert!(pts.len() > 1000, "{} points", pts.len());
    for p in pts.iter().step_by(13) {
        let p = Point3::from(p * 1000.0);
        let d = tris
            .iter()
            .map(|[a, b, c]| crate::render::point_triangle_distance(&p, a, b, c))
            .fold(f64::INFINITY, f64::min);
        // 0.05 mm depth quantisation, f32 storage.
        assert!(d < 0.1, "point {p} is {d} mm off the mesh");
    }
    // XYZ in the unit ball, background zero.
    let n = 128 * 128;
    for k in 0..n {
        let v = Vector3::new(crop.input[k], crop.input[n + k], crop.input[2 * n + k]);
        if crop.mask[k] > 0.5 {
            assert!(v.norm() <= 1.0 + 1e-6);
        } else {
            assert_eq!(v.norm(), 0.0);
        }
    }
}

#[test]
fn bilinear_xyz_crop_keeps_mask_and_background_zero() {
    let mesh = icosphere(40.0, 3);
    let t = Vector3::new(0.0, 0.0, 700.0);
    let (frame, mask, cam) = sphere_frame(&mesh, t);
    let (rec, gt) = record(&cam, t);
    let crop = prepare_crop(&frame, &mask, &rec, &gt, &CropOptions::ycbv()).unwrap();
    let n = 128 * 128;
    assert!(crop.mask.iter().filter(|&&m| m > 0.5).count() > 1000);
    for k in (0..n).filter(|&k| crop.mask[k] < 0.5) {
        assert_eq!(crop.input[k], 0.0);
    }
}

#[test]
fn degenerate_instances_give_skip_reasons() {
    let mesh = icosphere(40.0, 2);
    let t = Vector3::new(0.0, 0.0, 700.0);
    let (frame, mask, cam) = sphere_frame(&mesh, t);
    let (rec, gt) = record(&cam, t);
    let opts = CropOptions::default();
    let empty = vec![false; mask.len()];
    assert_eq!(
        prepare_crop(&frame, &empty, &rec, &gt, &opts),
        Err(SkipReason::EmptyMask)
    );
    let zero_depth = Frame {
        depth_raw: vec![0; frame.depth_raw.len()],
        ..frame.clone()
    };
    assert_eq!(
        prepare_crop(&zero_depth, &mask, &rec, &gt, &opts),
        Err(SkipReason::TooFewValidDepth { n: 0 })
    );
    let mut nan_rec = rec.clone();
    nan_rec.cam_k[(0, 0)] = f64::NAN;
    assert_eq!(
        prepare_crop(&frame, &mask, &nan_rec, &gt, &opts),
        Err(SkipReason::NonFiniteDepth)
    );
    let mut zero_f = rec.clone();
    zero_f.cam_k[(0, 0)] = 0.0;
    assert!(prepare_crop(&frame, &mask, &zero_f, &gt, &opts).is_err());
    let mut nan_t = gt.clone();
    nan_t.t_m2c_mm.x = f64::NAN;
    assert_eq!(
        prepare_crop(&frame, &mask, &rec, &nan_t, &opts),
        Err(SkipReason::NonFiniteDepth)
    );
    assert_eq!(
        prepare_crop(&frame, &mask[1..], &rec, &gt, &opts),
        Err(SkipReason::SizeMismatch)
    );
    let full = vec![true; mask.len()];
    assert_eq!(
        prepare_crop(&frame, &full, &rec, &gt, &opts),
        Err(SkipReason::CropOutsideImage)
    );
    let tiny_radius = CropOptions {
        r_n_m: 1e-6,
        ..opts
    };
    assert_eq!(
        prepare_crop(&frame, &mask, &rec, &gt, &tiny_radius),
        Err(SkipReason::NoPointWithinRadius)
    );
}

#[test]
fn load_crops_counts_degenerate_samples_and_keeps_good_ones() {
    let mesh = icosphere(40.0, 2);
    let t = Vector3::new(0.0, 0.0, 700.0);
    let (frame, mask, cam) = sphere_frame(&mesh, t);
    let dir = tempfile::tempdir().unwrap();
    let writer = SceneWriter::new(dir.path().join("000000"));
    let empty = vec![false; mask.len()];
    let zero_depth = vec![0u16; mask.len()];
    let obj = |id, m: &'static [bool]| SceneObject {
        obj_id: id,
        r_m2c: Matrix3::identity(),
        t_m2c_mm: t,
        mask: m,
        mask_visib: m,
    };
    let mask: &'static [bool] = Box::leak(mask.into_boxed_slice());
    let empty: &'static [bool] = Box::leak(empty.into_boxed_slice());
    for (im_id, depth, objects) in [
        (
            0,
            &frame.depth_raw,
            vec![obj(7, mask), obj(7, empty), obj(9, mask)],
        ),
        (1, &zero_depth, vec![obj(7, mask)]),
    ] {
        let image = SceneImage {
            cam_k: cam.k(),
            depth_scale: DEPTH_SCALE,
            width: cam.width,
            height: cam.height,
            rgb: &frame.rgb,
            depth_raw: depth,
            objects,
        };
        writer.add_image(im_id, &image).unwrap();
    }
    writer.finish().unwrap();
    let ds = BopDataset::open(dir.path()).unwrap();
    let set = load_crops(&ds, Some(&[7]), &CropOptions::default()).unwrap();
    assert_eq!(set.crops.len(), 1);
    assert_eq!((set.crops[0].im_id, set.crops[0].gt_index), (0, 0));
    assert_eq!(set.skipped.get("empty_mask"), Some(&1));
    assert_eq!(set.skipped.get("too_few_valid_depth"), Some(&1));
    let all = load_crops(&ds, None, &CropOptions::default()).unwrap();
    assert_eq!(all.crops.len(), 2);
    assert_eq!(all.crops[1].obj_id, 9);
}

#[test]
fn augmentation_shift_moves_points_and_translation_together() {
    let mesh = icosphere(40.0, 2);
    let t = Vector3::new(10.0, 5.0, 700.0);
    let (frame, mask, cam) = sphere_frame(&mesh, t);
    let (rec, gt) = record(&cam, t);
    let crop = prepare_crop(&frame, &mask, &rec, &gt, &CropOptions::default()).unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let shift_only = AugmentOptions {
        xyz_noise_m: 0.0,
        brightness: 0.0,
        contrast: 0.0,
        saturation: 0.0,
        hue: 0.0,
        ..Default::default()
    };
    let mut a = crop.clone();
    augment(&mut a, &mut rng, &shift_only);
    let shift = a.t_m2c_m() - crop.t_m2c_m();
    assert!(shift.norm() > 1e-4 && shift.amax() <= 0.03 + 1e-6);
    for (p, q) in crop.points_m().iter().zip(a.points_m()) {
        assert_relative_eq!(q - p, shift, epsilon = 1e-5);
    }
    // RGB untouched up to the normalisation round trip.
    for (x, y) in crop.input[3 * 128 * 128..]
        .iter()
        .zip(&a.input[3 * 128 * 128..])
    {
        assert_relative_eq!(x, y, epsilon = 1e-4);
    }
    // Full augmentation: noise bounded, background and mask unchanged, deterministic.
    let mut b = crop.clone();
    let mut c = crop.clone();
    augment(
        &mut b,
        &mut rand_pcg::Pcg64::seed_from_u64(9),
        &AugmentOptions::default(),
    );
    augment(
        &mut c,
        &mut rand_pcg::Pcg64::seed_from_u64(9),
        &AugmentOptions::default(),
    );
    assert_eq!(b, c);
    assert_eq!(b.mask, crop.mask);
    let n = 128 * 128;
    for k in 0..n {
        if crop.mask[k] < 0.5 {
            assert_eq!(b.input[k], 0.0);
        } else {
            let d = (b.input[k] - crop.input[k]).abs() as f64 * crop.r_n_m;
            assert!(d <= 0.04 + 1e-6);
        }
    }
}

proptest! {
    #[test]
    fn crop_square_is_inside_the_image_square_and_holds_the_box(
        x in 0i32..640, y in 0i32..480, w in 1i32..640, h in 1i32..480,
    ) {
        let (w, h) = (w.min(640 - x), h.min(480 - y));
        match crop_square([x, y, w, h], 640, 480) {
            Some((left, top, s)) => {
                prop_assert!(left + s <= 640 && top + s <= 480);
                let m = w.max(h) as usize;
                prop_assert_eq!(s, m + 2 * (m / 8));
                prop_assert!(left as i32 <= x && top as i32 <= y);
                prop_assert!(left + s >= (x + w) as usize && top + s >= (y + h) as usize);
            }
            None => {
                let m = w.max(h) as usize;
                prop_assert!(m + 2 * (m / 8) > 480);
            }
        }
    }
}

#[test]
fn hue_shift_by_a_full_turn_is_identity() {
    let p = [0.8, 0.3, 0.1];
    let q = augment::hue_shift_for_test(p, 1.0);
    for i in 0..3 {
        assert_relative_eq!(p[i], q[i], epsilon = 1e-5);
    }
}
