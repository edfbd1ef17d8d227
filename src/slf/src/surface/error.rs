use thiserror::Error;

use crate::svd::SvdError;
use crate::wls::WlsError;

#[derive(Debug, Error, PartialEq)]
pub enum SlfError {
    #[error("vertex {vertex}: {reason}")]
    Vertex { vertex: usize, reason: String },
    #[error("triangle {triangle} names vertex {vertex}, but the mesh has {vertex_count}")]
    TriangleIndex { triangle: usize, vertex: u32, vertex_count: usize },
    #[error("the mesh has {vertices} vertices but {normals} normals")]
    NormalCount { vertices: usize, normals: usize },
    #[error("image {image}: {field} has {found} entries, the mesh {expected} vertices")]
    ViewLength { image: usize, field: &'static str, expected: usize, found: usize },
    #[error("image {image}: the camera centre {eye_m:?} is not finite")]
    Eye { image: usize, eye_m: [f64; 3] },
    #[error("image {image}, vertex {vertex}: {source}")]
    Wls { image: usize, vertex: usize, source: WlsError },
    #[error("patch {patch}: {source}")]
    Svd { patch: usize, source: SvdError },
    #[error("{0}")]
    Config(String),
    #[error("the camera's transform from the object: {0}")]
    Transform(String),
    #[error("the camera's intrinsics: {0}")]
    Intrinsics(String),
    #[error("the image is {image:?} px, the camera {camera:?}")]
    ImageSize { camera: (usize, usize), image: (usize, usize) },
    #[error("the image's {field} has {found} entries, its size {expected} pixels")]
    ImageLength { field: &'static str, expected: usize, found: usize },
}
