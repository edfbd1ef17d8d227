//! Object meshes in the board frame B (metres; image-formation.md): the type and its
//! adjacency (the SLF core parameterises surface maps over triangle rings), OBJ and PLY
//! loaders and writers, validation and repair, built-in test objects, and a perturbed copy that
//! stands in for a scan of the object.

pub mod builtin;
mod error;
mod geometry;
mod load;
pub mod obj;
mod obj_write;
mod perturb;
pub mod ply;
mod ply_write;
mod rng;
mod save;
mod topology;
mod validate;

#[cfg(test)]
pub(crate) mod test_fixtures;
#[cfg(test)]
mod write_tests;

pub use error::MeshError;
pub use geometry::{Aabb, Mesh};
pub use load::{load_mesh, LoadedMesh};
pub use obj_write::write_obj;
pub use ply_write::{write_ply, PlyEncoding};
pub use save::{encode_mesh, save_mesh, MeshFormat};
pub use perturb::{perturb, PerturbSpec};
pub use topology::Edge;
pub use validate::{repair, validate, MeshReport, MeshRequirements, NonManifoldEdge, DEGENERATE_AREA_REL};
