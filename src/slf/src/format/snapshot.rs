//! An SLF as the file holds it: everything a renderer needs, in the precision the file
//! stores (f32), and nothing a renderer does not (the normal equations, the SVD's `V`).
//! [`SlfSnapshot::radiance`] evaluates it with the same partition of unity and view-map
//! read as the live fields, so a viewer of the file and the capture agree to f32.

use crate::surface::{view_map_bilinear, LocalFrame};
use crate::wls::{blend, blend_cells, disk_from_direction, Basis};

#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotGeometry {
    pub positions_m: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

/// Fixed centres shared by every vertex; per (vertex, centre) its coefficients and weight.
#[derive(Debug, Clone, PartialEq)]
pub struct WlsSnapshot {
    pub basis: Basis,
    pub support: f64,
    pub centres: Vec<[f64; 2]>,
    /// Index `((vertex · centres + centre) · 3 + channel) · terms + term`.
    pub coefficients: Vec<f32>,
    /// Index `vertex · centres + centre`; 0 where the centre has no data.
    pub weights: Vec<f32>,
}

/// Centres of its own per vertex, each with its own support: a quadtree field's cut
/// (`QuadtreeFit::cut_cells`, hierarchical or adaptive), solved cells only.
#[derive(Debug, Clone, PartialEq)]
pub struct WlsCellsSnapshot {
    pub basis: Basis,
    /// Per vertex, its first cell; its cells are `first_cell[v] .. first_cell[v] + cell_count[v]`.
    pub first_cell: Vec<u32>,
    pub cell_count: Vec<u32>,
    /// Per cell.
    pub centres: Vec<[f32; 2]>,
    pub supports: Vec<f32>,
    /// Index `(cell · 3 + channel) · terms + term`.
    pub coefficients: Vec<f32>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SvdSnapshot {
    pub rank: usize,
    pub view_map_size: usize,
    /// Per vertex, its patch.
    pub patch_of: Vec<u32>,
    /// Per vertex, its rows of `U_r`: index `(vertex · 3 + channel) · rank + j`.
    pub u: Vec<f32>,
    pub patch_centroids_m: Vec<[f32; 3]>,
    /// The normal whose frame the patch's view map is in.
    pub patch_normals: Vec<[f32; 3]>,
    /// Whether the patch has a view map (it took in at least one image).
    pub patch_has_map: Vec<bool>,
    /// Index `((patch · size + row) · size + column) · rank + j`.
    pub view_maps: Vec<f32>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ModelSnapshot {
    Wls(WlsSnapshot),
    WlsCells(WlsCellsSnapshot),
    Svd(SvdSnapshot),
}

#[derive(Debug, Clone, PartialEq)]
pub struct PartSnapshot {
    pub camera_position: String,
    pub model: ModelSnapshot,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SlfSnapshot {
    /// Grows with every snapshot written while the SLF is built (a viewer reloads when
    /// it changes); `PositionedField` uses the images taken in.
    pub sequence: u64,
    /// Images taken in, over all parts.
    pub images: u64,
    pub geometry: SnapshotGeometry,
    pub parts: Vec<PartSnapshot>,
}

fn widen(v: [f32; 3]) -> [f64; 3] {
    v.map(|x| x as f64)
}

impl SlfSnapshot {
    pub fn vertex_count(&self) -> usize {
        self.geometry.positions_m.len()
    }

    /// The sum over parts (camera positions), as `PositionedField` renders.
    pub fn radiance(&self, vertex: usize, eye_m: [f64; 3]) -> Option<[f64; 3]> {
        let mut sum: Option<[f64; 3]> = None;
        for part in 0..self.parts.len() {
            if let Some(v) = self.part_radiance(part, vertex, eye_m) {
                let s = sum.get_or_insert([0.0; 3]);
                for c in 0..3 {
                    s[c] += v[c];
                }
            }
        }
        sum
    }

    pub fn part_radiance(&self, part: usize, vertex: usize, eye_m: [f64; 3]) -> Option<[f64; 3]> {
        let position = widen(*self.geometry.positions_m.get(vertex)?);
        match &self.parts.get(part)?.model {
            ModelSnapshot::Wls(w) => {
                let frame = LocalFrame::from_normal(widen(self.geometry.normals[vertex]))?;
                let dir = frame.view_direction(position, eye_m)?;
                let x = disk_from_direction(dir)?;
                let terms = w.basis.len();
                let n = w.centres.len();
                blend(
                    w.basis,
                    w.support,
                    x,
                    w.centres.iter().enumerate().map(|(i, at)| {
                        let k = vertex * n + i;
                        if w.weights[k] <= 0.0 {
                            return (*at, None);
                        }
                        let c = &w.coefficients[k * 3 * terms..][..3 * terms];
                        (*at, Some(std::array::from_fn(|ch| std::array::from_fn(|t| if t < terms { c[ch * terms + t] as f64 } else { 0.0 }))))
                    }),
                )
            }
            ModelSnapshot::WlsCells(w) => {
                let frame = LocalFrame::from_normal(widen(self.geometry.normals[vertex]))?;
                let dir = frame.view_direction(position, eye_m)?;
                let x = disk_from_direction(dir)?;
                let terms = w.basis.len();
                let first = w.first_cell[vertex] as usize;
                blend_cells(
                    w.basis,
                    x,
                    (first..first + w.cell_count[vertex] as usize).map(|k| {
                        let c = &w.coefficients[k * 3 * terms..][..3 * terms];
                        let at = w.centres[k].map(|v| v as f64);
                        (at, w.supports[k] as f64, Some(std::array::from_fn(|ch| std::array::from_fn(|t| if t < terms { c[ch * terms + t] as f64 } else { 0.0 }))))
                    }),
                )
            }
            ModelSnapshot::Svd(s) => {
                let patch = s.patch_of[vertex] as usize;
                if !s.patch_has_map[patch] {
                    return None;
                }
                let frame = LocalFrame::from_normal(widen(s.patch_normals[patch]))?;
                let dir = frame.view_direction(widen(s.patch_centroids_m[patch]), eye_m)?;
                let x = disk_from_direction(dir)?;
                let texels = s.view_map_size * s.view_map_size * s.rank;
                let mut coef = vec![0.0; s.rank];
                view_map_bilinear(&s.view_maps[patch * texels..][..texels], s.view_map_size, s.rank, x, &mut coef);
                let u = &s.u[vertex * 3 * s.rank..][..3 * s.rank];
                Some(std::array::from_fn(|ch| (0..s.rank).map(|j| u[ch * s.rank + j] as f64 * coef[j]).sum()))
            }
        }
    }
}
