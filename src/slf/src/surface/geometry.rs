//! The surface an SLF lives on: vertex positions and normals in the object's (board)
//! frame, with each vertex's local frame computed once.

use super::error::SlfError;
use super::frame::LocalFrame;

#[derive(Debug, Clone)]
pub struct SurfaceGeometry {
    pub positions_m: Vec<[f64; 3]>,
    pub frames: Vec<LocalFrame>,
    pub triangles: Vec<[u32; 3]>,
}

impl SurfaceGeometry {
    /// Refuses a normal that is zero or not finite, a position that is not finite, and a
    /// triangle naming a vertex the mesh does not have.
    pub fn new(positions_m: Vec<[f64; 3]>, normals: &[[f64; 3]], triangles: Vec<[u32; 3]>) -> Result<SurfaceGeometry, SlfError> {
        if normals.len() != positions_m.len() {
            return Err(SlfError::NormalCount { vertices: positions_m.len(), normals: normals.len() });
        }
        let mut frames = Vec::with_capacity(normals.len());
        for (vertex, (n, p)) in normals.iter().zip(&positions_m).enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(SlfError::Vertex { vertex, reason: format!("position {p:?} is not finite") });
            }
            frames.push(LocalFrame::from_normal(*n).ok_or_else(|| SlfError::Vertex { vertex, reason: format!("normal {n:?} is zero or not finite") })?);
        }
        for (triangle, t) in triangles.iter().enumerate() {
            if let Some(vertex) = t.iter().copied().find(|v| *v as usize >= positions_m.len()) {
                return Err(SlfError::TriangleIndex { triangle, vertex, vertex_count: positions_m.len() });
            }
        }
        Ok(SurfaceGeometry { positions_m, frames, triangles })
    }

    pub fn vertex_count(&self) -> usize {
        self.positions_m.len()
    }

    /// The geometry as the SLF file stores it (f32; the frames follow from the normals).
    pub fn snapshot(&self) -> crate::format::SnapshotGeometry {
        crate::format::SnapshotGeometry {
            positions_m: self.positions_m.iter().map(|p| p.map(|x| x as f32)).collect(),
            normals: self.frames.iter().map(|f| f.normal.map(|x| x as f32)).collect(),
            triangles: self.triangles.clone(),
        }
    }
}
