//! A small scene with a known SLF, shared by the surface and format tests: a UV sphere,
//! a smooth glossy-looking radiance, eyes over the upper hemisphere.

use crate::surface::{SurfaceGeometry, SurfaceLightField, VertexView};

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// A UV sphere of radius 1 around the origin (poles are single vertices).
pub fn sphere(rings: usize, segments: usize) -> SurfaceGeometry {
    let mut positions = vec![[0.0, 0.0, 1.0]];
    for i in 1..rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / segments as f64;
            positions.push([theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()]);
        }
    }
    positions.push([0.0, 0.0, -1.0]);
    let last = positions.len() as u32 - 1;
    let at = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
    let mut triangles = Vec::new();
    for j in 0..segments {
        triangles.push([0, at(1, j), at(1, j + 1)]);
        triangles.push([last, at(rings - 1, j + 1), at(rings - 1, j)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    let normals = positions.clone();
    SurfaceGeometry::new(positions, &normals, triangles).unwrap()
}

/// A smooth glossy-looking SLF: a diffuse term varying over the surface and a broad
/// lobe about a fixed world direction, both seen toward the eye.
pub fn truth(p: [f64; 3], n: [f64; 3], eye: [f64; 3]) -> [f64; 3] {
    let d = unit([eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]]);
    let light = unit([0.3, -0.2, 1.0]);
    let nd = dot(n, d).max(0.0);
    let h = unit([light[0] + d[0], light[1] + d[1], light[2] + d[2]]);
    let spec = dot(n, h).max(0.0).powi(6);
    let albedo = 0.5 + 0.2 * (3.0 * p[0]).sin() * p[2];
    [albedo * (0.4 + 0.3 * nd) + 0.5 * spec, 0.8 * albedo * (0.4 + 0.3 * nd) + 0.5 * spec, 0.6 * albedo + 0.5 * spec]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = dot(v, v).sqrt();
    v.map(|x| x / n)
}

/// Eyes on a Fibonacci spiral over the upper hemisphere at distance 6.
pub fn eyes(count: usize, phase: f64) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            let z = 0.15 + 0.85 * (i as f64 + 0.5) / count as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64 + phase;
            [6.0 * r * phi.cos(), 6.0 * r * phi.sin(), 6.0 * z]
        })
        .collect()
}

pub fn view_samples(g: &SurfaceGeometry, eye: [f64; 3]) -> (Vec<[f64; 3]>, Vec<bool>) {
    let mut radiance = Vec::new();
    let mut seen = Vec::new();
    for (p, f) in g.positions_m.iter().zip(&g.frames) {
        let facing = f.view_direction(*p, eye).unwrap()[2] > 0.1;
        seen.push(facing);
        radiance.push(if facing { truth(*p, f.normal, eye) } else { [0.0; 3] });
    }
    (radiance, seen)
}

pub fn train(field: &mut dyn SurfaceLightField, g: &SurfaceGeometry, views: &[[f64; 3]]) {
    for (image, eye) in views.iter().enumerate() {
        let (radiance, seen) = view_samples(g, *eye);
        field.incorporate(&VertexView { image, eye_m: *eye, radiance: &radiance, seen: &seen }).unwrap();
    }
    field.finish().unwrap();
}

