//! The SLF over a mesh: both representations behind one interface.
//!
//! An image reaches the core as its samples at the mesh's vertices ([`VertexView`]):
//! the radiance each vertex sends toward the camera, whether the vertex was seen
//! (visible, unsaturated, valid, not masked by the rig), and the camera's centre in the
//! object's frame. The direction a sample belongs to is the one from the vertex to the
//! camera's centre, in the vertex's [`LocalFrame`] (near-field: each vertex has its own).
//!
//! - [`WlsField`]: one incremental weighted least-squares fit per vertex (seed ch. 4).
//! - [`SvdField`]: one online SVD per patch ([`ring_patches`]), its images' coefficients
//!   resampled into a view map over the patch's hemisphere ([`ViewMap`]; seed ch. 3).
//! - [`QualityTracker`]: the data-driven quality heuristic ψ and the next-best view.
//! - [`PositionedField`]: one partial SLF per camera position, summed when rendered
//!   (image-formation.md: images from different camera positions see different
//!   windows of the probe, so they are samples of different functions).

mod error;
mod frame;
mod geometry;
mod patches;
mod positioned;
mod quality;
mod svd_field;
mod view_map;
mod wls_field;

#[cfg(test)]
mod tests;

pub use error::SlfError;
pub use frame::LocalFrame;
pub use geometry::SurfaceGeometry;
pub use patches::{ring_patches, vertex_neighbours};
pub use positioned::PositionedField;
pub use quality::{file_quality, hemisphere_directions, QualityConfig, QualityTracker};
pub use svd_field::{SvdField, SvdFieldConfig};
pub use view_map::{bilinear as view_map_bilinear, ViewMap};
pub use wls_field::{PointModelConfig, WlsField};

/// One image's samples at every vertex of the surface.
#[derive(Debug, Clone, Copy)]
pub struct VertexView<'a> {
    /// The image's id, unique within the field.
    pub image: usize,
    /// The camera's centre in the object's frame.
    pub eye_m: [f64; 3],
    /// Radiance toward the camera, per vertex (ignored where not seen).
    pub radiance: &'a [[f64; 3]],
    pub seen: &'a [bool],
}

impl VertexView<'_> {
    pub(crate) fn check(&self, vertex_count: usize) -> Result<(), SlfError> {
        for (field, found) in [("radiance", self.radiance.len()), ("seen", self.seen.len())] {
            if found != vertex_count {
                return Err(SlfError::ViewLength { image: self.image, field, expected: vertex_count, found });
            }
        }
        if !self.eye_m.iter().all(|v| v.is_finite()) {
            return Err(SlfError::Eye { image: self.image, eye_m: self.eye_m });
        }
        Ok(())
    }
}

/// What both representations do.
pub trait SurfaceLightField {
    /// Take one image in (a stream: images arrive one at a time).
    fn incorporate(&mut self, view: &VertexView) -> Result<(), SlfError>;
    /// The end of the stream: complete whatever waits (the SVD's columns that could not
    /// be filled yet). Rendering before `finish` uses what is in so far.
    fn finish(&mut self) -> Result<(), SlfError>;
    /// The radiance vertex `vertex` sends toward `eye_m`; `None` where the field has no
    /// data near that direction.
    fn radiance(&mut self, vertex: usize, eye_m: [f64; 3]) -> Option<[f64; 3]>;
    fn name(&self) -> &'static str;
    fn geometry(&self) -> &SurfaceGeometry;
    /// What the SLF file stores of this field (`crate::format`).
    fn snapshot_model(&mut self) -> Result<crate::format::ModelSnapshot, SlfError>;
}
