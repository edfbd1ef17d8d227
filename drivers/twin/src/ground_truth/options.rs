//! What a ground-truth render is asked for, what it returns, and the surface it shades.

use vilcap_scene::material::{Material, SpatialMaterial};

/// Light-grid rows in Reference mode unless asked otherwise: 128 × 64 cells, about
/// 2.8° each; finer than this mostly buys time, since sub-cells take the horizon.
pub const DEFAULT_LIGHT_ROWS: usize = 64;
/// Light-grid rows in Preview mode.
pub const PREVIEW_LIGHT_ROWS: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RenderMode {
    /// `PREVIEW_LIGHT_ROWS` base rows with bright cells refined (light_grid.rs,
    /// `Refinement`: a sun keeps its own texels), horizon cells merged into one light
    /// each, one ray per pixel at its centre; visibility from a shadow map per cell
    /// (shadow_maps.rs) and the light loop in f32 (preview.rs).
    Preview,
    /// `light_rows` base rows, refined the same way, horizon cells split 4 × 4 with a
    /// light per sub-cell, `samples_per_pixel` rays.
    Reference,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    pub mode: RenderMode,
    /// Camera rays per pixel (Reference): Latin-hypercube positions in the pixel from
    /// `seed`; 1 = the pixel centre. The pixel's value is their mean (a miss counts as
    /// black).
    pub samples_per_pixel: u32,
    /// Worker threads; 0 = as many as the machine has. The result does not depend on it.
    pub threads: usize,
    pub seed: u64,
    /// Light-grid rows in Reference mode (capped at the probe's own rows).
    pub light_rows: usize,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { mode: RenderMode::Reference, samples_per_pixel: 1, threads: 0, seed: 0, light_rows: DEFAULT_LIGHT_ROWS }
    }
}

/// A rendered image: linear RGB radiance, row-major, row 0 at the top (y down).
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<[f64; 3]>,
    /// The camera ray through the pixel's centre hits the object (first).
    pub object_mask: Vec<bool>,
    /// The camera ray through the pixel's centre hits a mirrored sphere (first).
    pub mirror_mask: Vec<bool>,
}

impl Image {
    pub fn pixel(&self, col: u32, row: u32) -> Option<([f64; 3], bool)> {
        if col >= self.width || row >= self.height {
            return None;
        }
        let i = (row * self.width + col) as usize;
        Some((self.rgb[i], self.object_mask[i]))
    }
}

/// The object's reflectance.
#[derive(Clone, Copy)]
pub enum Surface<'a> {
    /// The project's BRDF (brdf.rs), uniform or varying over UV (a mesh without UVs
    /// reads (0, 0)).
    Material(&'a (dyn SpatialMaterial + Sync)),
    /// f = ρ/π exactly. Needed for a furnace test: the project's material keeps a
    /// Schlick lobe even at F0 = 0, so it is not Lambertian (its albedo is still 1 for
    /// ρ = 1, but its shape under a non-uniform probe is not ρ/π).
    Lambertian { albedo: [f64; 3] },
}

/// The BRDF at one surface point.
#[derive(Debug, Clone, Copy)]
pub(crate) enum PointBrdf {
    Material(Material),
    Lambertian([f64; 3]),
}

impl Surface<'_> {
    pub(crate) fn at(&self, uv: Option<[f64; 2]>) -> PointBrdf {
        match self {
            Surface::Material(m) => PointBrdf::Material(m.material_at(uv.unwrap_or([0.0, 0.0]))),
            Surface::Lambertian { albedo } => PointBrdf::Lambertian(*albedo),
        }
    }
}

impl PointBrdf {
    /// f(ωi, ωo), cosine not included. The material is zero unless n·ωo > 0 as well; the
    /// Lambertian term only needs n·ωi > 0 (it does not depend on ωo, and the caller has
    /// already kept back faces out).
    /// The slow path pixel_brdf.rs is tested against.
    #[cfg(test)]
    pub(crate) fn eval(&self, n: [f64; 3], wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
        match self {
            PointBrdf::Material(m) => m.eval(n, wi, wo),
            PointBrdf::Lambertian(rho) => {
                if crate::geometry::vec3::dot(n, wi) > 0.0 {
                    rho.map(|r| r / std::f64::consts::PI)
                } else {
                    [0.0; 3]
                }
            }
        }
    }
}
