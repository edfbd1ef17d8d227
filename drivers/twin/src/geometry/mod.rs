//! Rays, a pinhole camera and a BVH over the object's mesh: what the twin needs to find
//! which surface point a camera pixel sees and whether a direction from it is blocked.
//!
//! Plain `[f64; 3]` vectors for points and directions (the `Mesh`, `Material` and probe
//! types use them); nalgebra only where a transform is (`Camera::world_from_camera`).
//!
//! - vec3.rs: the few vector operations.
//! - ray.rs: `Ray`, checked at construction (unit direction).
//! - triangle.rs: Möller–Trumbore, with its tolerances stated.
//! - bvh.rs / bvh_build.rs: the hierarchy and its deterministic build.
//! - hit.rs: what a hit reports, with interpolated attributes.
//! - terminator.rs: the shadow-ray origin that keeps smooth-shaded convex meshes from
//!   shadowing themselves.
//! - camera.rs: the pinhole camera (OpenCV optical frame, pixel centres at integers).

// `!(x > 0.0)` is how these checks refuse NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub(crate) mod aabb;
mod bvh;
pub(crate) mod bvh_build;
mod camera;
mod error;
mod hit;
mod ray;
mod terminator;
mod triangle;
pub(crate) mod vec3;

#[cfg(test)]
mod tests;

pub use bvh::Bvh;
pub use camera::Camera;
pub use error::GeometryError;
pub use hit::Hit;
pub use ray::Ray;
pub use terminator::shadow_ray_origin;
pub use triangle::{intersect_triangle, TriangleHit, BARYCENTRIC_TOLERANCE, PARALLEL_TOLERANCE};
