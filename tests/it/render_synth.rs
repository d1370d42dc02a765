//! The renderer and `gpsym synth` against real meshes: rendered depth lies on the posed mesh,
//! a synthetic dataset reads back what was rendered, crops of it lie on the GT-posed mesh, and
//! the output is byte-identical for a seed.

use crate::common;

use gpsym::bop::BopDataset;
use gpsym::bop::scene::mask_bbox;
use gpsym::data::{CropOptions, load_crops};
use gpsym::mesh::Mesh;
use gpsym::render::{
    Appearance, Camera, RenderObject, RenderOptions, posed_triangles, render, silhouette,
    surface_distances_mm,
};
use gpsym::report::Unit;
use gpsym::synth::{SynthOptions, synthesize};
use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use std::collections::BTreeMap;
use std::path::Path;

fn object<'a>(mesh: &'a Mesh, r: Matrix3<f64>, t: Vector3<f64>) -> RenderObject<'a> {
    RenderObject {
        mesh,
        r_m2c: r,
        t_m2c_mm: t,
        mesh_to_mm: Unit::guess(mesh.diameter()).to_mm(),
        appearance: Appearance::Plain([128, 128, 128]),
    }
}

#[test]
fn rendered_depth_of_real_meshes_lies_on_the_posed_mesh() {
    let tless = Mesh::load(common::tless_models().join("obj_000027.ply")).unwrap();
    let bowl = Mesh::load(common::ycbv_models().join("024_bowl/textured.obj")).unwrap();
    let cam = Camera::primesense_640x480();
    for (mesh, expect_scale) in [(&tless, 1.0), (&bowl, 1000.0)] {
        let r = *Rotation3::from_euler_angles(0.4, -1.0, 2.0).matrix();
        let obj = object(mesh, r, Vector3::new(-20.0, 15.0, 800.0));
        assert_eq!(obj.mesh_to_mm, expect_scale, "{}", mesh.source().display());
        let img = render(&[obj], &cam, &RenderOptions::default()).unwrap();
        let mask = img.mask_of(0);
        let n = mask.iter().filter(|&&m| m).count();
        assert!(n > 5000, "{}: {n} pixels", mesh.source().display());
        let d = surface_distances_mm(&img.depth_mm, &mask, &cam, &posed_triangles(&obj), n / 400);
        let worst = d.iter().cloned().fold(0.0, f64::max);
        assert!(
            worst < 0.01,
            "{}: worst {worst} mm",
            mesh.source().display()
        );
        assert_eq!(silhouette(&obj, &cam).unwrap(), mask);
    }
}

fn synth_options(seed: u64) -> SynthOptions {
    SynthOptions {
        models_dir: common::tless_models(),
        obj_ids: vec![27, 5],
        n_images: 6,
        seed,
        depth_noise_sigma_mm: 0.0,
        images_per_scene: 4,
        ..Default::default()
    }
}

#[test]
fn synth_dataset_reads_back_what_was_rendered_and_crops_lie_on_the_mesh() {
    let out = tempfile::tempdir().unwrap();
    let opts = synth_options(11);
    let summary = synthesize(&opts, out.path(), &|| {}).unwrap();
    assert_eq!((summary.images, summary.scenes), (6, 2));
    let ds = BopDataset::open(out.path()).unwrap();
    assert_eq!(ds.images().len(), 6);
    let keys: Vec<(u32, u32)> = ds.images().iter().map(|r| (r.scene_id, r.im_id)).collect();
    assert_eq!(keys, vec![(0, 0), (0, 1), (0, 2), (0, 3), (1, 0), (1, 1)]);
    let cam = opts.camera();
    let meshes: BTreeMap<u32, Mesh> = [5, 27]
        .into_iter()
        .map(|id| {
            let p = common::tless_models().join(format!("obj_{id:06}.ply"));
            (id, Mesh::load(p).unwrap())
        })
        .collect();
    let mut instances = 0;
    for rec in ds.images() {
        assert_eq!(rec.cam_k, cam.k());
        assert_eq!(rec.depth_scale, 0.1);
        let frame = ds.load_frame(rec).unwrap();
        assert_eq!((frame.width, frame.height), (640, 480));
        let depth_mm: Vec<f32> = frame.depth_raw.iter().map(|&d| d as f32 * 0.1).collect();
        for gt in &rec.gts {
            instances += 1;
            assert!(gt.obj_id == 5 || gt.obj_id == 27);
            let obj = object(&meshes[&gt.obj_id], gt.r_m2c, gt.t_m2c_mm);
            // The full mask is exactly the silhouette of the read-back pose: pose, K exact.
            let full = ds.load_mask(rec, gt.gt_index).unwrap();
            assert_eq!(silhouette(&obj, &cam).unwrap(), full);
            let visib = ds.load_mask_visib(rec, gt.gt_index).unwrap();
            assert!(visib.iter().zip(&full).all(|(v, f)| !v || *f));
            assert_eq!(gt.bbox_visib, mask_bbox(&visib, 640));
            assert_eq!(gt.px_count_visib, visib.iter().filter(|&&m| m).count());
            // Depth under the visible mask lies on the GT-posed mesh (0.05 mm quantisation).
            let d = surface_distances_mm(&depth_mm, &visib, &cam, &posed_triangles(&obj), 37);
            let worst = d.iter().cloned().fold(0.0, f64::max);
            assert!(
                worst < 0.5,
                "image {}, gt {}: {worst} mm",
                rec.im_id,
                gt.gt_index
            );
        }
    }
    assert_eq!(instances, summary.instances);

    let set = load_crops(&ds, None, &CropOptions::default()).unwrap();
    let skipped: usize = set.skipped.values().sum();
    assert_eq!(set.crops.len() + skipped, instances);
    assert!(set.crops.len() * 2 >= instances, "{:?}", set.skipped);
    for crop in &set.crops {
        let rec = ds
            .images()
            .iter()
            .find(|r| (r.scene_id, r.im_id) == (crop.scene_id, crop.im_id))
            .unwrap();
        let gt = &rec.gts[crop.gt_index];
        approx::assert_relative_eq!(crop.t_m2c_m(), gt.t_m2c_mm * 0.001, epsilon = 1e-6);
        assert_eq!(crop.r_m2c, gt.r_m2c.cast::<f32>());
        let obj = object(&meshes[&gt.obj_id], gt.r_m2c, gt.t_m2c_mm);
        let tris = posed_triangles(&obj);
        let pts = crop.points_m();
        assert!(pts.len() > 100);
        for p in pts.iter().step_by(pts.len() / 50 + 1) {
            let p = Point3::from(p * 1000.0);
            let d = tris
                .iter()
                .map(|[a, b, c]| gpsym::render::point_triangle_distance(&p, a, b, c))
                .fold(f64::INFINITY, f64::min);
            assert!(
                d < 0.5,
                "crop {:?}: {d} mm off",
                (crop.im_id, crop.gt_index)
            );
        }
    }
}

fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn synth_is_byte_identical_for_a_seed() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let mut opts = synth_options(3);
    opts.n_images = 3;
    opts.depth_noise_sigma_mm = 1.0;
    synthesize(&opts, a.path(), &|| {}).unwrap();
    synthesize(&opts, b.path(), &|| {}).unwrap();
    let (fa, fb) = (files(a.path()), files(b.path()));
    assert!(fa.len() > 10);
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (k, v) in &fa {
        assert!(v == &fb[k], "{k} differs");
    }
    opts.seed = 4;
    synthesize(&opts, c.path(), &|| {}).unwrap();
    assert_ne!(
        fa["000000/depth/000000.png"],
        files(c.path())["000000/depth/000000.png"]
    );
}

#[test]
fn synth_cli_writes_a_dataset_and_rejects_bad_input() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("ds");
    let models = common::tless_models();
    let run = |objects: &str, dir: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gpsym"))
            .args(["synth", "--models"])
            .arg(&models)
            .args([
                "--objects",
                objects,
                "--images",
                "2",
                "--seed",
                "7",
                "--out",
            ])
            .arg(dir)
            .args(["--width", "320", "--height", "240"])
            .output()
            .unwrap()
    };
    let ok = run("27,5", &dir);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let ds = BopDataset::open(&dir).unwrap();
    assert_eq!(ds.images().len(), 2);
    assert_eq!(ds.load_frame(&ds.images()[0]).unwrap().width, 320);
    // Unknown object id, non-empty output folder: clear errors, non-zero exit.
    let bad = run("99", &out.path().join("other"));
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("object id 99"));
    let again = run("27", &dir);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("not empty"));
}
