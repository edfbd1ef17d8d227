//! The shared incremental surface-light-field core (seed chapters 3 and 4, with the
//! corrections in the last section of `image-formation.md`).
//!
//! - `svd`: Brand's online SVD in `f32` with a working rank of `2r`, Gram–Schmidt twice
//!   per update, periodic re-orthonormalisation, and imputation of missing entries
//!   through the pseudo-inverse of the known rows (the seed's `(U₊S)⁻¹` is not an
//!   inverse: `U₊` is not orthogonal); at `finish`, the kept images' hidden entries
//!   filled again by their conditional mean under a Gaussian over the images (EM) and
//!   the factorisation rebuilt, so rows hidden in the first images are not left to a
//!   basis fitted without them.
//! - `wls`: incremental weighted least squares per surface point — linear and quadratic
//!   bases, Wendland weights, partition-of-unity evaluation normalised after
//!   interpolation, centre layouts (grid, concentric disk, jittered), hierarchical and
//!   adaptive quadtree construction.
//! - `surface`: the SLF over a mesh, both representations behind one interface.
//! - `format`: the SLF file (docs/slf-format.md), written as the SLF is built.
//! - `sampling`: an HDR image into a `surface::VertexView` — projection through a
//!   pinhole camera, visibility by a depth buffer of the mesh, masks, bilinear samples.

pub mod sampling;
pub mod format;
pub mod surface;
pub mod svd;
pub mod wls;

#[cfg(test)]
mod test_scene;
