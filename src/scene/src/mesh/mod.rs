//! Object meshes in the board frame B (metres; image-formation.md): the type and its
//! adjacency (the SLF core parameterises surface maps over triangle rings), OBJ and PLY
//! loaders, validation and repair, built-in test objects, and a perturbed copy that
//! stands in for a scan of the object.

pub mod builtin;
mod error;
mod geometry;
mod load;
pub mod obj;
mod perturb;
pub mod ply;
mod rng;
mod topology;
mod validate;

#[cfg(test)]
mod test_fixtures;

pub use error::MeshError;
pub use geometry::{Aabb, Mesh};
pub use load::{load_mesh, LoadedMesh};
pub use perturb::{perturb, PerturbSpec};
pub use topology::Edge;
pub use validate::{repair, validate, MeshReport, MeshRequirements, NonManifoldEdge, DEGENERATE_AREA_REL};
