//! The WLS representation: each vertex's radiance as a function of the view direction
//! in its local frame, fitted by incremental weighted least squares on the disk
//! (`crate::wls`), with fixed centres or a quadtree of them.

use crate::format::{ModelSnapshot, WlsCellsSnapshot, WlsSnapshot};
use crate::wls::{AdaptiveConfig, PointFit, PointFitConfig, QuadtreeFit};

use super::error::SlfError;
use super::geometry::SurfaceGeometry;
use super::{SurfaceLightField, VertexView};

#[derive(Debug, Clone, PartialEq)]
pub enum PointModelConfig {
    /// Fixed centres (a layout) with one support radius.
    Centres(PointFitConfig),
    /// Hierarchical or adaptive quadtree construction.
    Quadtree(AdaptiveConfig),
}

#[derive(Debug, Clone)]
enum PointModel {
    Centres(PointFit),
    Quadtree(QuadtreeFit),
}

impl PointModel {
    fn new(config: &PointModelConfig) -> Result<PointModel, crate::wls::WlsError> {
        Ok(match config {
            PointModelConfig::Centres(c) => PointModel::Centres(PointFit::new(c.clone())?),
            PointModelConfig::Quadtree(c) => PointModel::Quadtree(QuadtreeFit::new(*c)?),
        })
    }
    fn add(&mut self, dir: [f64; 3], value: [f64; 3]) -> Result<(), crate::wls::WlsError> {
        match self {
            PointModel::Centres(f) => f.add(dir, value, 1.0),
            PointModel::Quadtree(f) => f.add(dir, value, 1.0),
        }
    }
    fn eval(&mut self, dir: [f64; 3]) -> Option<[f64; 3]> {
        match self {
            PointModel::Centres(f) => f.eval(dir),
            PointModel::Quadtree(f) => f.eval(dir),
        }
    }
}

/// Below this many vertices a thread costs more than it saves.
const MIN_VERTICES_PER_THREAD: usize = 2048;

/// Vertices `first ..` (as many as `points` holds) take their samples from `view`.
fn incorporate_range(points: &mut [Option<PointModel>], first: usize, geometry: &SurfaceGeometry, config: &PointModelConfig, view: &VertexView) -> Result<(), SlfError> {
    for (k, slot) in points.iter_mut().enumerate() {
        let vertex = first + k;
        if !view.seen[vertex] {
            continue;
        }
        let frame = &geometry.frames[vertex];
        let Some(dir) = frame.view_direction(geometry.positions_m[vertex], view.eye_m) else { continue };
        // Seen from behind its own tangent plane: a visibility test let through a
        // grazing sample; the function is not defined there.
        if dir[2] <= 0.0 {
            continue;
        }
        let point = match slot {
            Some(p) => p,
            slot => slot.insert(PointModel::new(config).map_err(|e| SlfError::Config(e.to_string()))?),
        };
        point.add(dir, view.radiance[vertex]).map_err(|source| SlfError::Wls { image: view.image, vertex, source })?;
    }
    Ok(())
}

pub struct WlsField {
    geometry: SurfaceGeometry,
    config: PointModelConfig,
    /// Built when a vertex is first seen: most of a capture's storage is in the fits,
    /// and a vertex never seen needs none.
    points: Vec<Option<PointModel>>,
}

impl WlsField {
    pub fn new(geometry: SurfaceGeometry, config: PointModelConfig) -> Result<WlsField, SlfError> {
        // Fail on a bad configuration now, not at the first sample.
        PointModel::new(&config).map_err(|e| SlfError::Config(e.to_string()))?;
        let n = geometry.vertex_count();
        Ok(WlsField { geometry, config, points: vec![None; n] })
    }
}

impl WlsField {
    /// A quadtree field as the file stores it: each vertex's cut, solved cells only.
    fn cells_snapshot(&mut self, basis: crate::wls::Basis) -> WlsCellsSnapshot {
        let terms = basis.len();
        let mut out = WlsCellsSnapshot { basis, first_cell: Vec::new(), cell_count: Vec::new(), centres: Vec::new(), supports: Vec::new(), coefficients: Vec::new() };
        for point in self.points.iter_mut() {
            let cells = match point {
                Some(PointModel::Quadtree(fit)) => fit.cut_cells(),
                _ => Vec::new(),
            };
            out.first_cell.push(out.centres.len() as u32);
            out.cell_count.push(cells.len() as u32);
            for cell in cells {
                out.centres.push(cell.centre.map(|v| v as f32));
                out.supports.push(cell.support as f32);
                for row in &cell.coefficients {
                    out.coefficients.extend(row[..terms].iter().map(|v| *v as f32));
                }
            }
        }
        out
    }
}

impl SurfaceLightField for WlsField {
    /// The vertices are independent: the mesh is split into one contiguous range per
    /// core. On an error each range stops at its first; the lowest range's is returned.
    fn incorporate(&mut self, view: &VertexView) -> Result<(), SlfError> {
        view.check(self.geometry.vertex_count())?;
        let n = self.geometry.vertex_count();
        let threads = std::thread::available_parallelism().map_or(1, |t| t.get()).min(n / MIN_VERTICES_PER_THREAD).max(1);
        let (geometry, config) = (&self.geometry, &self.config);
        if threads == 1 {
            return incorporate_range(&mut self.points, 0, geometry, config, view);
        }
        let chunk = n.div_ceil(threads);
        let results: Vec<Result<(), SlfError>> = std::thread::scope(|s| {
            let handles: Vec<_> = self.points.chunks_mut(chunk).enumerate().map(|(k, points)| s.spawn(move || incorporate_range(points, k * chunk, geometry, config, view))).collect();
            handles.into_iter().map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
        });
        results.into_iter().collect()
    }

    fn finish(&mut self) -> Result<(), SlfError> {
        Ok(())
    }

    fn radiance(&mut self, vertex: usize, eye_m: [f64; 3]) -> Option<[f64; 3]> {
        let frame = self.geometry.frames.get(vertex)?;
        let dir = frame.view_direction(self.geometry.positions_m[vertex], eye_m)?;
        if dir[2] < 0.0 {
            return None;
        }
        self.points[vertex].as_mut()?.eval(dir)
    }

    fn name(&self) -> &'static str {
        "wls"
    }

    fn geometry(&self) -> &SurfaceGeometry {
        &self.geometry
    }

    fn snapshot_model(&mut self) -> Result<ModelSnapshot, SlfError> {
        let config = match &self.config {
            PointModelConfig::Centres(config) => config,
            PointModelConfig::Quadtree(q) => return Ok(ModelSnapshot::WlsCells(self.cells_snapshot(q.basis))),
        };
        let (basis, terms, count) = (config.basis, config.basis.len(), config.centres.len());
        let mut coefficients = vec![0.0f32; self.points.len() * count * 3 * terms];
        let mut weights = vec![0.0f32; self.points.len() * count];
        for (vertex, point) in self.points.iter_mut().enumerate() {
            let Some(PointModel::Centres(fit)) = point else { continue };
            for (i, (coef, weight)) in fit.solved_centres().into_iter().enumerate() {
                let k = vertex * count + i;
                weights[k] = weight as f32;
                for (ch, row) in coef.iter().enumerate() {
                    for t in 0..terms {
                        coefficients[(k * 3 + ch) * terms + t] = row[t] as f32;
                    }
                }
            }
        }
        Ok(ModelSnapshot::Wls(WlsSnapshot { basis, support: config.support, centres: config.centres.clone(), coefficients, weights }))
    }
}
