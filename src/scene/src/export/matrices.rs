//! Transforms as the JSON writes them: 4 × 4, row-major, acting on column vectors
//! (`p_to = M p_from`, translation in the last column).

use nalgebra::{Isometry3, Rotation3};

pub(crate) fn rows4(iso: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let m = iso.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

pub(crate) fn rows3(r: &Rotation3<f64>) -> [[f64; 3]; 3] {
    let m = r.matrix();
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}
