//! A small synthetic SLF (a UV sphere with a view-dependent WLS part), for tests and
//! for trying the viewer without a capture.

use vilcap_slf::format::{ModelSnapshot, PartSnapshot, SlfSnapshot, SnapshotGeometry, VertexQuality, WlsSnapshot};
use vilcap_slf::wls::Basis;

/// A unit sphere of `rings` × `segments`, its radiance `(0.3 + 0.2 z + 0.1 x_d) · tint`
/// per channel, with `x_d` the view's disk coordinate in the vertex's frame (one WLS
/// centre at the disk's centre, linear basis). Vertices below `z = −0.6` have no data.
pub fn sphere(rings: u32, segments: u32, sequence: u64, images: u64, tint: [f32; 3]) -> SlfSnapshot {
    let mut positions = Vec::new();
    for r in 0..=rings {
        let theta = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * s as f64 / segments as f64;
            positions.push([(theta.sin() * phi.cos()) as f32, (theta.sin() * phi.sin()) as f32, theta.cos() as f32]);
        }
    }
    let mut triangles = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let (a, b) = (r * segments + s, r * segments + (s + 1) % segments);
            let (c, d) = (a + segments, b + segments);
            if r > 0 {
                triangles.push([a, c, b]);
            }
            if r + 1 < rings {
                triangles.push([b, c, d]);
            }
        }
    }
    let n = positions.len();
    let support = 1.5;
    let mut coefficients = Vec::with_capacity(n * 9);
    let mut weights = Vec::with_capacity(n);
    for p in &positions {
        for t in tint {
            coefficients.extend_from_slice(&[(0.3 + 0.2 * p[2]) * t, 0.1 * t, 0.0]);
        }
        weights.push(if p[2] < -0.6 { 0.0 } else { 1.0 + p[2] });
    }
    SlfSnapshot {
        sequence,
        images,
        geometry: SnapshotGeometry { normals: positions.clone(), positions_m: positions, triangles },
        parts: vec![PartSnapshot {
            camera_position: "cam0".into(),
            model: ModelSnapshot::Wls(WlsSnapshot { basis: Basis::Linear, support, centres: vec![[0.0, 0.0]], coefficients, weights }),
        }],
    }
}

/// A known ψ over `snapshot`'s vertices, for the overlay's tests: both parts
/// `(1 + z) / 2` at a vertex of height `z` (so ψ = √2 · (1 + z)/2, 0 at the bottom of
/// the unit sphere, √2 at its top), and not known (NaN) where `x > 0.5`.
pub fn psi_pattern(snapshot: &SlfSnapshot) -> VertexQuality {
    VertexQuality::from_parts(snapshot.geometry.positions_m.iter().map(|p| {
        let part = (1.0 + p[2] as f64) / 2.0;
        (p[0] <= 0.5).then_some((part, part))
    }))
}
