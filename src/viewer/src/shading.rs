//! What each vertex carries into the pipeline for one eye: its radiance toward the eye
//! (scaled by the exposure) and what the overlay shows there (ψ from the file, or the
//! sampling density), evaluated on the CPU.

use crate::overlay::Overlay;
use vilcap_slf::format::{ModelSnapshot, SlfSnapshot, VertexQuality};
use vilcap_slf::surface::LocalFrame;
use vilcap_slf::wls::{disk_from_direction, wendland_c2};

/// One vertex of the vertex buffer (shaders/slf_view.wgsl's `VertexIn`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuVertex {
    pub position_m: [f32; 3],
    /// `(radiance · exposure · w, w)` with `w` 1 where the SLF has data toward the eye
    /// and 0 where not: the shader divides the interpolated colour by the interpolated
    /// `w`, which blends over the corners with data as the CPU renderer does.
    pub colour: [f32; 4],
    /// `(value · k, k)`, blended across a triangle as `colour` is: for
    /// [`Overlay::Psi`], ψ with `k` 1 where it is known and 0 where not (NaN); for
    /// [`Overlay::Density`] the sampling density toward the eye, 0 (none) to 1 (well
    /// sampled), with `k` 1; unused (`(0, 1)`) with the overlay off.
    pub overlay: [f32; 2],
}

fn widen(v: [f32; 3]) -> [f64; 3] {
    v.map(|x| x as f64)
}

/// Every vertex's radiance toward `eye_m` (`None`: no data), over the available cores.
pub fn radiance(snapshot: &SlfSnapshot, eye_m: [f64; 3]) -> Vec<Option<[f64; 3]>> {
    let n = snapshot.vertex_count();
    let mut out = vec![None; n];
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get()).min(8);
    let chunk = n.div_ceil(threads).max(256);
    std::thread::scope(|scope| {
        for (k, part) in out.chunks_mut(chunk).enumerate() {
            scope.spawn(move || {
                for (i, slot) in part.iter_mut().enumerate() {
                    *slot = snapshot.radiance(k * chunk + i, eye_m);
                }
            });
        }
    });
    out
}

/// Whether a vertex faces the eye (its normal toward it).
pub fn faces(snapshot: &SlfSnapshot, vertex: usize, eye_m: [f64; 3]) -> bool {
    let p = widen(snapshot.geometry.positions_m[vertex]);
    let n = widen(snapshot.geometry.normals[vertex]);
    (0..3).map(|k| n[k] * (eye_m[k] - p[k])).sum::<f64>() > 0.0
}

/// The viewer's exposure rule, `vilcap render`'s over the vertices facing the eye: the
/// median of their lit green values maps to 1.
pub fn auto_exposure(snapshot: &SlfSnapshot, radiance: &[Option<[f64; 3]>], eye_m: [f64; 3]) -> f64 {
    crate::tonemap::auto_exposure(radiance.iter().enumerate().filter(|(v, _)| faces(snapshot, *v, eye_m)).filter_map(|(_, r)| r.map(|r| r[1] as f32)))
}

/// The file's sampling density toward `eye_m`, per vertex, in [0, 1] — shown as the
/// overlay where the file holds no ψ, a proxy for ψ's ψ_h part. For a WLS part:
/// `Σᵢ wendland_c2(‖x − cᵢ‖, h) · weightᵢ` over the vertex's centres at the view's disk
/// point `x`, divided by its 95th percentile over the vertices facing the eye (so 1 is
/// as well sampled as the best-sampled 5 % of what is seen) and clamped to 1; a
/// quadtree (`wls-cells`) part likewise with each cell's own support and weight 1
/// (only solved cells are stored). For an SVD
/// part: 1 where the vertex's patch has a view map, 0 where not. Over parts, the most.
/// Where the view toward `eye_m` falls on vertex `v`'s disk (`None`: behind it).
fn disk_point(g: &vilcap_slf::format::SnapshotGeometry, v: usize, eye_m: [f64; 3]) -> Option<[f64; 2]> {
    local_view(g, v, eye_m).and_then(disk_from_direction)
}

/// The direction toward `eye_m` in vertex `v`'s local frame (z the normal).
fn local_view(g: &vilcap_slf::format::SnapshotGeometry, v: usize, eye_m: [f64; 3]) -> Option<[f64; 3]> {
    LocalFrame::from_normal(widen(g.normals[v])).and_then(|f| f.view_direction(widen(g.positions_m[v]), eye_m))
}

/// `best` raised to each vertex's `raw` density over the 95th percentile of those
/// facing the eye, clamped to 1.
fn keep_densest(snapshot: &SlfSnapshot, eye_m: [f64; 3], raw: &[f64], best: &mut [f32]) {
    let mut seen: Vec<f64> = (0..raw.len()).filter(|v| faces(snapshot, *v, eye_m)).map(|v| raw[v]).filter(|d| *d > 0.0 && d.is_finite()).collect();
    let reference = if seen.is_empty() {
        1.0
    } else {
        let k = ((seen.len() as f64 * 0.95) as usize).min(seen.len() - 1);
        *seen.select_nth_unstable_by(k, f64::total_cmp).1
    };
    for (b, r) in best.iter_mut().zip(raw) {
        *b = b.max((r / reference).clamp(0.0, 1.0) as f32);
    }
}

pub fn sampling_density(snapshot: &SlfSnapshot, eye_m: [f64; 3]) -> Vec<f32> {
    let n = snapshot.vertex_count();
    let g = &snapshot.geometry;
    let mut best = vec![0f32; n];
    for part in &snapshot.parts {
        match &part.model {
            ModelSnapshot::Wls(w) => {
                let c = w.centres.len();
                let raw: Vec<f64> = (0..n)
                    .map(|v| {
                        let Some(x) = disk_point(g, v, eye_m) else { return 0.0 };
                        w.centres
                            .iter()
                            .enumerate()
                            .map(|(i, at)| {
                                let weight = w.weights[v * c + i].max(0.0) as f64;
                                if weight == 0.0 {
                                    return 0.0;
                                }
                                wendland_c2(((x[0] - at[0]).powi(2) + (x[1] - at[1]).powi(2)).sqrt(), w.support) * weight
                            })
                            .sum()
                    })
                    .collect();
                keep_densest(snapshot, eye_m, &raw, &mut best);
            }
            ModelSnapshot::WlsCells(w) => {
                // Σ φ of the vertex's cells at the view's disk point, against the best 5 %.
                let raw: Vec<f64> = (0..n)
                    .map(|v| {
                        let Some(x) = disk_point(g, v, eye_m) else { return 0.0 };
                        let first = w.first_cell[v] as usize;
                        (first..first + w.cell_count[v] as usize)
                            .map(|k| {
                                let at = w.centres[k];
                                wendland_c2(((x[0] - at[0] as f64).powi(2) + (x[1] - at[1] as f64).powi(2)).sqrt(), w.supports[k] as f64)
                            })
                            .sum()
                    })
                    .collect();
                keep_densest(snapshot, eye_m, &raw, &mut best);
            }
            ModelSnapshot::Svd(s) => {
                for (b, patch) in best.iter_mut().zip(&s.patch_of) {
                    if s.patch_has_map.get(*patch as usize).copied().unwrap_or(false) {
                        *b = 1.0;
                    }
                }
            }
        }
    }
    best
}

/// ψ of vertex `v` toward the eye, as the seed's heuristic ψ(s, t, θ, φ) is: from the
/// file's ψ_h per hemisphere direction where it has them, else its stored ψ (also for
/// a vertex facing away).
fn psi_toward_eye(snapshot: &SlfSnapshot, quality: &VertexQuality, v: usize, eye_m: [f64; 3]) -> f32 {
    match local_view(&snapshot.geometry, v, eye_m) {
        Some(dir) if dir[2] > 0.0 && quality.directional.is_some() => quality.psi_toward(v, dir),
        _ => quality.psi.get(v).copied().unwrap_or(f32::NAN),
    }
}

/// The vertex buffer for one eye. `exposure`: the one to use, or `None` for the
/// automatic rule; returns the exposure used. `quality` is read for [`Overlay::Psi`]
/// (without it, ψ shows as unknown).
pub fn shade(snapshot: &SlfSnapshot, quality: Option<&VertexQuality>, eye_m: [f64; 3], exposure: Option<f64>, overlay: Overlay) -> (Vec<GpuVertex>, f64) {
    let radiance = radiance(snapshot, eye_m);
    let exposure = exposure.unwrap_or_else(|| auto_exposure(snapshot, &radiance, eye_m));
    let n = radiance.len();
    let values: Vec<[f32; 2]> = match overlay {
        Overlay::Off => vec![[0.0, 1.0]; n],
        Overlay::Density => sampling_density(snapshot, eye_m).into_iter().map(|d| [d, 1.0]).collect(),
        Overlay::Psi => (0..n).map(|v| quality.map(|q| psi_toward_eye(snapshot, q, v, eye_m)).filter(|p| !p.is_nan()).map_or([0.0, 0.0], |p| [p, 1.0])).collect(),
    };
    let vertices = radiance
        .iter()
        .zip(&snapshot.geometry.positions_m)
        .zip(values)
        .map(|((r, p), d)| GpuVertex {
            position_m: *p,
            colour: match r {
                Some(r) => {
                    let c = r.map(|x| (x * exposure).clamp(-1e30, 1e30) as f32);
                    [c[0], c[1], c[2], 1.0]
                }
                None => [0.0; 4],
            },
            overlay: d,
        })
        .collect();
    (vertices, exposure)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::{psi_pattern, sphere};
    use vilcap_slf::format::DirectionalPsiH;

    /// With ψ_h per direction the overlay follows the eye: each vertex well sampled
    /// only toward its normal shows a low ψ seen head-on and a high one seen from the
    /// side; without, the stored ψ whatever the eye.
    #[test]
    fn the_psi_overlay_follows_the_eye_where_the_file_has_psi_h_per_direction() {
        let snapshot = sphere(12, 16, 1, 1, [1.0; 3]);
        let n = snapshot.vertex_count();
        let directions: Vec<[f32; 3]> = vec![[0.0, 0.0, 1.0], [0.8, 0.0, 0.6], [-0.8, 0.0, 0.6], [0.0, 0.8, 0.6], [0.0, -0.8, 0.6]];
        let k = directions.len();
        let mut quality = VertexQuality::from_parts((0..n).map(|_| Some((0.0, 0.8))));
        quality.directional = Some(DirectionalPsiH { directions, psi_h: (0..n * k).map(|i| if i % k == 0 { 0.0 } else { 1.0 }).collect() });
        let psi_at = |quality: &VertexQuality, eye: [f64; 3]| shade(&snapshot, Some(quality), eye, Some(1.0), Overlay::Psi).0.iter().map(|v| v.overlay).collect::<Vec<_>>();
        let from_above = psi_at(&quality, [0.0, 0.0, 50.0]);
        // The top vertex (the pole, normal +z) seen head-on, then from the side.
        let top = (0..n).max_by(|a, b| snapshot.geometry.positions_m[*a][2].total_cmp(&snapshot.geometry.positions_m[*b][2])).unwrap();
        assert!(from_above[top][0] < 0.05 && from_above[top][1] == 1.0, "{:?}", from_above[top]);
        let from_the_side = psi_at(&quality, [50.0, 0.0, 20.0]);
        assert!(from_the_side[top][0] > 0.95, "{:?}", from_the_side[top]);
        // Without directions: the stored ψ (here √(0 + 0.8²)) from anywhere.
        quality.directional = None;
        assert!((psi_at(&quality, [50.0, 0.0, 20.0])[top][0] - 0.8).abs() < 1e-6);
        // The known-ψ pattern keeps working as before.
        let pattern = psi_pattern(&snapshot);
        assert!(shade(&snapshot, Some(&pattern), [0.0, 0.0, 50.0], Some(1.0), Overlay::Psi).0.iter().any(|v| v.overlay[1] == 0.0));
    }
}
