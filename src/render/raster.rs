//! The z-buffer core: projects every object's triangles, bins them into horizontal bands and
//! rasterises the bands in parallel. Each pixel ends with the nearest surface's depth, object and
//! triangle; shading is a separate pass over that buffer (`super::shade`).

use super::{Camera, RenderObject};
use rayon::prelude::*;

/// Rows per band: small enough for load balance on a few cores, large enough that a triangle
/// rarely spans many bands.
const BAND_ROWS: usize = 16;

/// Surfaces closer than this (mm) are not drawn: there is no near-plane clipping, so a triangle
/// that crosses it is dropped whole.
pub(crate) const NEAR_MM: f64 = 1.0;

/// What the z-buffer holds per pixel.
pub(crate) struct ZBuffer {
    /// z (mm, camera frame) of the nearest surface; `f64::INFINITY` where none.
    pub depth_mm: Vec<f64>,
    /// Index of the object in the slice passed to [`rasterize`]; −1 where none.
    pub object: Vec<i32>,
    /// Face index within that object's mesh; meaningless where `object` is −1.
    pub face: Vec<u32>,
}

/// A projected triangle: screen `(u, v)` of each corner and the reciprocal camera depth.
struct ProjTri {
    object: i32,
    face: u32,
    uv: [[f64; 2]; 3],
    inv_z: [f64; 3],
    /// Inclusive pixel bounds, already clamped to the image.
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

fn project(objects: &[RenderObject<'_>], cam: &Camera) -> Vec<ProjTri> {
    let (w, h) = (cam.width as f64, cam.height as f64);
    let mut tris = Vec::new();
    for (oi, obj) in objects.iter().enumerate() {
        // Camera-frame vertices (mm), then their projections.
        let cam_pts: Vec<[f64; 3]> = obj
            .mesh
            .vertices()
            .par_iter()
            .map(|v| {
                let p = obj.r_m2c * (v.coords * obj.mesh_to_mm) + obj.t_m2c_mm;
                [p.x, p.y, p.z]
            })
            .collect();
        for (fi, f) in obj.mesh.faces().iter().enumerate() {
            let c = [
                cam_pts[f[0] as usize],
                cam_pts[f[1] as usize],
                cam_pts[f[2] as usize],
            ];
            if c.iter()
                .any(|p| !p.iter().all(|x| x.is_finite()) || p[2] <= NEAR_MM)
            {
                continue;
            }
            let uv = c.map(|p| [cam.fx * p[0] / p[2] + cam.cx, cam.fy * p[1] / p[2] + cam.cy]);
            let umin = uv[0][0].min(uv[1][0]).min(uv[2][0]);
            let umax = uv[0][0].max(uv[1][0]).max(uv[2][0]);
            let vmin = uv[0][1].min(uv[1][1]).min(uv[2][1]);
            let vmax = uv[0][1].max(uv[1][1]).max(uv[2][1]);
            // Pixel centres sit at integer (u, v) (OpenCV), so a triangle covers the integer
            // points inside its screen bounds.
            if umax < 0.0 || vmax < 0.0 || umin > w - 1.0 || vmin > h - 1.0 {
                continue;
            }
            let area = edge(uv[0], uv[1], uv[2]);
            if area.abs() < 1e-12 {
                continue;
            }
            tris.push(ProjTri {
                object: oi as i32,
                face: fi as u32,
                uv,
                inv_z: c.map(|p| 1.0 / p[2]),
                x0: umin.max(0.0).ceil() as usize,
                x1: umax.min(w - 1.0).floor() as usize,
                y0: vmin.max(0.0).ceil() as usize,
                y1: vmax.min(h - 1.0).floor() as usize,
            });
        }
    }
    tris
}

/// Twice the signed area of (a, b, p).
#[inline]
fn edge(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Rasterises all objects into one z-buffer. Deterministic: within a band triangles are visited
/// in (object, face) order and a later one wins only when strictly nearer.
pub(crate) fn rasterize(objects: &[RenderObject<'_>], cam: &Camera) -> ZBuffer {
    let (w, h) = (cam.width, cam.height);
    let tris = project(objects, cam);
    let n_bands = h.div_ceil(BAND_ROWS);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); n_bands];
    for (i, t) in tris.iter().enumerate() {
        if t.x0 > t.x1 || t.y0 > t.y1 {
            continue;
        }
        for bin in &mut bins[t.y0 / BAND_ROWS..=t.y1 / BAND_ROWS] {
            bin.push(i as u32);
        }
    }
    let mut zb = ZBuffer {
        depth_mm: vec![f64::INFINITY; w * h],
        object: vec![-1; w * h],
        face: vec![0; w * h],
    };
    let band_len = BAND_ROWS * w;
    zb.depth_mm
        .par_chunks_mut(band_len)
        .zip(zb.object.par_chunks_mut(band_len))
        .zip(zb.face.par_chunks_mut(band_len))
        .zip(bins.par_iter())
        .enumerate()
        .for_each(|(band, (((depth, object), face), bin))| {
            let row0 = band * BAND_ROWS;
            let row1 = (row0 + BAND_ROWS).min(h) - 1;
            for &ti in bin {
                let t = &tris[ti as usize];
                let area = edge(t.uv[0], t.uv[1], t.uv[2]);
                let inv_area = 1.0 / area;
                for y in t.y0.max(row0)..=t.y1.min(row1) {
                    let row = (y - row0) * w;
                    for x in t.x0..=t.x1 {
                        let p = [x as f64, y as f64];
                        let l0 = edge(t.uv[1], t.uv[2], p) * inv_area;
                        let l1 = edge(t.uv[2], t.uv[0], p) * inv_area;
                        let l2 = edge(t.uv[0], t.uv[1], p) * inv_area;
                        if l0 < 0.0 || l1 < 0.0 || l2 < 0.0 {
                            continue;
                        }
                        // 1/z is affine in screen space: this is perspective-correct depth.
                        let inv_z = l0 * t.inv_z[0] + l1 * t.inv_z[1] + l2 * t.inv_z[2];
                        let z = 1.0 / inv_z;
                        let k = row + x;
                        if z < depth[k] {
                            depth[k] = z;
                            object[k] = t.object;
                            face[k] = t.face;
                        }
                    }
                }
            }
        });
    zb
}
