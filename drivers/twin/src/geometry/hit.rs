//! What a hit reports. Attributes are interpolated with the hit's barycentric weights.

/// The closest surface point along a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance along the ray, metres (the ray's direction is unit).
    pub t_m: f64,
    /// Index into `Mesh::triangles`.
    pub triangle: usize,
    /// Weights of the triangle's corners 0, 1, 2 (they sum to 1).
    pub barycentric: [f64; 3],
    /// The hit point, interpolated from the corners (on the flat triangle).
    pub position_m: [f64; 3],
    /// Unit normal of the flat triangle by its winding (outward for a mesh wound
    /// counter-clockwise seen from outside) — NOT flipped toward the ray.
    pub geometric_normal: [f64; 3],
    /// Interpolated vertex normals, normalised; the geometric normal where the mesh has
    /// none or they cancel.
    pub shading_normal: [f64; 3],
    /// Interpolated UV, where the mesh has UVs.
    pub uv: Option<[f64; 2]>,
    /// The ray arrived from the side the geometric normal points to.
    pub front_face: bool,
}
