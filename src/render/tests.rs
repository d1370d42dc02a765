use super::*;
use crate::mesh::shapes::{cuboid, icosphere};
use approx::assert_relative_eq;
use nalgebra::{Rotation3, Vector3};

fn posed<'a>(mesh: &'a Mesh, rot: Rotation3<f64>, t: Vector3<f64>) -> RenderObject<'a> {
    RenderObject {
        mesh,
        r_m2c: *rot.matrix(),
        t_m2c_mm: t,
        mesh_to_mm: 1.0,
        appearance: Appearance::Checker {
            a: [255, 0, 0],
            b: [0, 0, 255],
            cell_mm: 10.0,
        },
    }
}

#[test]
fn toy_depth_back_projects_onto_the_posed_mesh() {
    let mesh = icosphere(60.0, 3);
    let obj = posed(
        &mesh,
        Rotation3::from_euler_angles(0.3, -0.7, 1.1),
        Vector3::new(30.0, -20.0, 700.0),
    );
    let cam = Camera::primesense_640x480();
    let img = render(&[obj], &cam, &RenderOptions::default()).unwrap();
    let mask = img.mask_of(0);
    let n = mask.iter().filter(|&&m| m).count();
    assert!(n > 10_000, "only {n} pixels drawn");
    let d = surface_distances_mm(&img.depth_mm, &mask, &cam, &posed_triangles(&obj), 7);
    let worst = d.iter().cloned().fold(0.0, f64::max);
    // f32 storage of ~700 mm depth: ~1e-4 mm.
    assert!(worst < 1e-3, "worst distance {worst} mm");
}

#[test]
fn nearer_object_occludes_farther_one() {
    let far = cuboid(80.0, 80.0, 10.0, 1);
    let near = cuboid(20.0, 20.0, 20.0, 1);
    let id = Rotation3::identity();
    let objs = [
        posed(&far, id, Vector3::new(0.0, 0.0, 1000.0)),
        posed(&near, id, Vector3::new(0.0, 0.0, 600.0)),
    ];
    let cam = Camera::primesense_640x480();
    let img = render(&objs, &cam, &RenderOptions::default()).unwrap();
    let centre = 240 * 640 + 320;
    assert_eq!(img.instance[centre], 1);
    assert_relative_eq!(img.depth_mm[centre], 580.0, epsilon = 1e-3);
    // Full silhouette of the far object covers the centre, its visible mask does not.
    let full = silhouette(&objs[0], &cam).unwrap();
    assert!(full[centre]);
    assert!(!img.mask_of(0)[centre]);
    let visible_far = img.mask_of(0);
    assert!(visible_far.iter().zip(&full).all(|(v, f)| !v || *f));
}

#[test]
fn rendering_is_deterministic_for_a_seed_and_noise_changes_with_it() {
    let mesh = icosphere(50.0, 2);
    let obj = posed(&mesh, Rotation3::identity(), Vector3::new(0.0, 0.0, 800.0));
    let cam = Camera::primesense_640x480();
    let mut opts = RenderOptions {
        depth_noise_sigma_mm: 1.0,
        rgb_noise_sigma: 3.0,
        ..Default::default()
    };
    let mut rng = Pcg64::seed_from_u64(5);
    opts.randomize(&mut rng, cam.width, cam.height);
    let a = render(&[obj], &cam, &opts).unwrap();
    let b = render(&[obj], &cam, &opts).unwrap();
    assert_eq!(a, b);
    opts.seed ^= 1;
    let c = render(&[obj], &cam, &opts).unwrap();
    assert_eq!(a.instance, c.instance);
    assert_ne!(a.depth_mm, c.depth_mm);
}

#[test]
fn point_clouds_and_bad_cameras_are_errors() {
    let sphere = icosphere(50.0, 1);
    let cloud = crate::mesh::Mesh::new("cloud", sphere.vertices().to_vec(), Vec::new()).unwrap();
    let obj = posed(&cloud, Rotation3::identity(), Vector3::new(0.0, 0.0, 800.0));
    let cam = Camera::primesense_640x480();
    assert!(render(&[obj], &cam, &RenderOptions::default()).is_err());
    let mesh = icosphere(50.0, 1);
    let obj = posed(&mesh, Rotation3::identity(), Vector3::new(0.0, 0.0, 800.0));
    let bad = Camera { fx: 0.0, ..cam };
    assert!(render(&[obj], &bad, &RenderOptions::default()).is_err());
}

#[test]
fn object_behind_the_camera_draws_nothing() {
    let mesh = icosphere(50.0, 1);
    let obj = posed(&mesh, Rotation3::identity(), Vector3::new(0.0, 0.0, -500.0));
    let cam = Camera::primesense_640x480();
    let img = render(&[obj], &cam, &RenderOptions::default()).unwrap();
    assert!(img.instance.iter().all(|&i| i == -1));
    assert!(img.depth_mm.iter().all(|&d| d == 0.0));
}
