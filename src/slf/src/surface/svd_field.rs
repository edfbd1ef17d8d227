//! The SVD representation (seed ch. 3): the surface split into patches (triangle rings,
//! `patches.rs`); per patch one online SVD whose columns are images (rows: the patch's
//! vertices × RGB), occluded samples imputed (`crate::svd`); and a view map per patch
//! that turns a view direction into the rank-`r` coefficients, resampled from the
//! directions the images were taken from. A patch is small against the camera's
//! distance, so one direction — from the patch's centroid, in the frame of its mean
//! normal — stands for all its vertices in an image.

use crate::format::{ModelSnapshot, SvdSnapshot};
use crate::svd::{OnlineSvd, OnlineSvdConfig};

use super::error::SlfError;
use super::frame::LocalFrame;
use super::geometry::SurfaceGeometry;
use super::patches::{ring_patches, vertex_neighbours};
use super::view_map::ViewMap;
use super::{SurfaceLightField, VertexView};
use crate::wls::disk_from_direction;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SvdFieldConfig {
    pub rank: usize,
    /// Texels per side of each patch's view map.
    pub view_map_size: usize,
}

impl Default for SvdFieldConfig {
    fn default() -> Self {
        SvdFieldConfig { rank: 4, view_map_size: 24 }
    }
}

struct Patch {
    vertices: Vec<u32>,
    centroid_m: [f64; 3],
    frame: LocalFrame,
    svd: OnlineSvd,
    /// Every image the patch took in, and where its direction falls on the disk.
    images: Vec<(usize, [f64; 2])>,
    map: Option<ViewMap>,
    map_stale: bool,
}

/// Below this many patches a thread costs more than it saves.
const MIN_PATCHES_PER_THREAD: usize = 256;

/// Patches `first ..` (as many as `patches` holds) take their columns from `view`.
fn incorporate_patches(patches: &mut [Patch], first: usize, view: &VertexView) -> Result<(), SlfError> {
    for (k, p) in patches.iter_mut().enumerate() {
        let id = first + k;
        if !p.vertices.iter().any(|v| view.seen[*v as usize]) {
            continue;
        }
        let Some(dir) = p.frame.view_direction(p.centroid_m, view.eye_m) else { continue };
        let Some(at) = disk_from_direction(dir) else { continue };
        let mut column = Vec::with_capacity(3 * p.vertices.len());
        let mut known = Vec::with_capacity(3 * p.vertices.len());
        for v in &p.vertices {
            let seen = view.seen[*v as usize];
            for c in 0..3 {
                column.push(if seen { view.radiance[*v as usize][c] as f32 } else { 0.0 });
                known.push(seen);
            }
        }
        p.svd.update_masked(view.image, &column, &known).map_err(|source| SlfError::Svd { patch: id, source })?;
        p.images.push((view.image, at));
        p.map_stale = true;
    }
    Ok(())
}

pub struct SvdField {
    geometry: SurfaceGeometry,
    config: SvdFieldConfig,
    patches: Vec<Patch>,
    /// (patch, row within the patch) per vertex.
    place: Vec<(usize, usize)>,
}

impl SvdField {
    pub fn new(geometry: SurfaceGeometry, config: SvdFieldConfig) -> Result<SvdField, SlfError> {
        if config.view_map_size < 2 {
            return Err(SlfError::Config(format!("view_map_size {} must be at least 2", config.view_map_size)));
        }
        let neighbours = vertex_neighbours(geometry.vertex_count(), &geometry.triangles);
        let mut place = vec![(0, 0); geometry.vertex_count()];
        let mut patches = Vec::new();
        for (id, vertices) in ring_patches(&neighbours).into_iter().enumerate() {
            let k = vertices.len() as f64;
            let mut centroid_m = [0.0; 3];
            let mut normal = [0.0; 3];
            for (row, v) in vertices.iter().enumerate() {
                place[*v as usize] = (id, row);
                for c in 0..3 {
                    centroid_m[c] += geometry.positions_m[*v as usize][c] / k;
                    normal[c] += geometry.frames[*v as usize].normal[c];
                }
            }
            // Opposite normals in one patch (a knife edge) cancel: the seed vertex's frame
            // is then the patch's.
            let frame = LocalFrame::from_normal(normal).unwrap_or(geometry.frames[vertices[0] as usize]);
            let svd = OnlineSvd::new(3 * vertices.len(), OnlineSvdConfig::new(config.rank)).map_err(|source| SlfError::Svd { patch: id, source })?;
            patches.push(Patch { vertices, centroid_m, frame, svd, images: Vec::new(), map: None, map_stale: false });
        }
        Ok(SvdField { geometry, config, patches, place })
    }

    /// Vertex `vertex`'s radiance in image `image` as the patch's factorisation gives it
    /// back (no view map): how well the rank-`r` fit holds the images it took in.
    pub fn reconstructed(&self, vertex: usize, image: usize) -> Option<[f64; 3]> {
        let (patch, row) = *self.place.get(vertex)?;
        let column = self.patches[patch].svd.reconstruct(image).ok()?;
        Some([0, 1, 2].map(|c| column[3 * row + c] as f64))
    }

    pub fn patch_count(&self) -> usize {
        self.patches.len()
    }

    fn refresh_map(&mut self, patch: usize) {
        let p = &mut self.patches[patch];
        if !p.map_stale {
            return;
        }
        let samples: Vec<([f64; 2], Vec<f64>)> = p.images.iter().filter_map(|(image, at)| p.svd.coefficients(*image).ok().map(|c| (*at, c))).collect();
        let values = samples.first().map_or(0, |s| s.1.len());
        p.map = ViewMap::resample(&samples, values, self.config.view_map_size);
        p.map_stale = false;
    }
}

impl SurfaceLightField for SvdField {
    /// The patches are independent: one contiguous range of them per core. On an
    /// error each range stops at its first; the lowest range's is returned.
    fn incorporate(&mut self, view: &VertexView) -> Result<(), SlfError> {
        view.check(self.geometry.vertex_count())?;
        let n = self.patches.len();
        let threads = std::thread::available_parallelism().map_or(1, |t| t.get()).min(n / MIN_PATCHES_PER_THREAD).max(1);
        if threads == 1 {
            return incorporate_patches(&mut self.patches, 0, view);
        }
        let chunk = n.div_ceil(threads);
        let results: Vec<Result<(), SlfError>> = std::thread::scope(|s| {
            let handles: Vec<_> = self.patches.chunks_mut(chunk).enumerate().map(|(k, patches)| s.spawn(move || incorporate_patches(patches, k * chunk, view))).collect();
            handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
        });
        results.into_iter().collect()
    }

    fn finish(&mut self) -> Result<(), SlfError> {
        for (id, p) in self.patches.iter_mut().enumerate() {
            p.svd.finish().map_err(|source| SlfError::Svd { patch: id, source })?;
            p.map_stale = true;
        }
        Ok(())
    }

    fn radiance(&mut self, vertex: usize, eye_m: [f64; 3]) -> Option<[f64; 3]> {
        let (patch, row) = *self.place.get(vertex)?;
        self.refresh_map(patch);
        let p = &self.patches[patch];
        let map = p.map.as_ref()?;
        let dir = p.frame.view_direction(p.centroid_m, eye_m)?;
        let mut coef = vec![0.0; map.values()];
        if !map.at_direction(dir, &mut coef) {
            return None;
        }
        let u = p.svd.u();
        let mut out = [0.0; 3];
        for (c, o) in out.iter_mut().enumerate() {
            *o = coef.iter().enumerate().map(|(j, k)| u[(3 * row + c, j)] as f64 * k).sum();
        }
        Some(out)
    }

    fn name(&self) -> &'static str {
        "svd"
    }

    fn geometry(&self) -> &SurfaceGeometry {
        &self.geometry
    }

    fn snapshot_model(&mut self) -> Result<ModelSnapshot, SlfError> {
        let r = self.config.rank;
        let size = self.config.view_map_size;
        let n = self.geometry.vertex_count();
        let mut u = vec![0.0f32; n * 3 * r];
        let mut patch_of = vec![0u32; n];
        let mut view_maps = vec![0.0f32; self.patches.len() * size * size * r];
        let mut has_map = vec![false; self.patches.len()];
        for patch in 0..self.patches.len() {
            self.refresh_map(patch);
            let p = &self.patches[patch];
            let basis = p.svd.u();
            // A patch whose basis has fewer than r directions stores zeros past them.
            let kept = basis.ncols().min(r);
            for (row, v) in p.vertices.iter().enumerate() {
                let v = *v as usize;
                patch_of[v] = patch as u32;
                for ch in 0..3 {
                    for j in 0..kept {
                        u[(v * 3 + ch) * r + j] = basis[(3 * row + ch, j)];
                    }
                }
            }
            if let Some(map) = &p.map {
                has_map[patch] = true;
                let k = map.values().min(r);
                let block = &mut view_maps[patch * size * size * r..][..size * size * r];
                for (t, texel) in map.texels().chunks(map.values().max(1)).enumerate().take(size * size) {
                    for j in 0..k {
                        block[t * r + j] = texel[j] as f32;
                    }
                }
            }
        }
        Ok(ModelSnapshot::Svd(SvdSnapshot {
            rank: r,
            view_map_size: size,
            patch_of,
            u,
            patch_centroids_m: self.patches.iter().map(|p| p.centroid_m.map(|x| x as f32)).collect(),
            patch_normals: self.patches.iter().map(|p| p.frame.normal.map(|x| x as f32)).collect(),
            patch_has_map: has_map,
            view_maps,
        }))
    }
}
