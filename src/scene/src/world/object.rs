//! `[world.object]`: the object on the board. Its mesh is `mesh_file` (OBJ or PLY,
//! relative to the rig file's folder) or `builtin`, not both; `position_m` and
//! `rotation_xyz_deg` place the mesh in the board frame `B`: `p_B = R p_mesh + t`.
//! Material: material/brdf.rs's coupled Lambert + GGX (`albedo_fraction`,
//! `f0_fraction`, `ggx_alpha_rel`). `[world.object.scan]`: the perturbed copy the
//! capture is given instead of the true mesh (mesh/perturb.rs).

use super::frame::rotation_from_xyz_deg;
use crate::mesh::{builtin, Mesh, PerturbSpec};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    #[serde(default)]
    pub mesh_file: Option<String>,
    #[serde(default)]
    pub builtin: Option<String>,
    #[serde(default)]
    pub position_m: [f64; 3],
    #[serde(default)]
    pub rotation_xyz_deg: [f64; 3],
    #[serde(default = "albedo")]
    pub albedo_fraction: [f64; 3],
    #[serde(default = "f0")]
    pub f0_fraction: [f64; 3],
    #[serde(default = "alpha")]
    pub ggx_alpha_rel: f64,
    #[serde(default)]
    pub scan: Option<ScanSpec>,
}

fn albedo() -> [f64; 3] {
    [0.5; 3]
}
fn f0() -> [f64; 3] {
    [0.04; 3]
}
fn alpha() -> f64 {
    0.3
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScanSpec {
    #[serde(default)]
    pub noise_m: f64,
    #[serde(default = "one")]
    pub decimate_to_fraction: f64,
    #[serde(default)]
    pub offset_m: [f64; 3],
    #[serde(default)]
    pub seed: u64,
}

fn one() -> f64 {
    1.0
}

impl ScanSpec {
    pub fn perturb_spec(&self) -> PerturbSpec {
        PerturbSpec { noise_m: self.noise_m, seed: self.seed, offset_m: self.offset_m, decimate_to_fraction: self.decimate_to_fraction }
    }
}

/// The built-in objects (mesh/builtin.rs), by the names a rig file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BuiltinObject {
    /// `default-object`: the demo's bumpy 40 mm sphere.
    DefaultObject,
    /// `sphere`: a UV sphere of radius 40 mm, 64 × 32.
    Sphere,
    /// `torus`: major radius 40 mm, tube 15 mm, 64 × 32.
    Torus,
}

impl BuiltinObject {
    pub const NAMES: [&'static str; 3] = ["default-object", "sphere", "torus"];

    pub fn from_name(name: &str) -> Option<BuiltinObject> {
        Some(match name {
            "default-object" => BuiltinObject::DefaultObject,
            "sphere" => BuiltinObject::Sphere,
            "torus" => BuiltinObject::Torus,
            _ => return None,
        })
    }

    pub fn mesh(self) -> Mesh {
        match self {
            BuiltinObject::DefaultObject => builtin::default_object(),
            BuiltinObject::Sphere => builtin::uv_sphere(0.04, 64, 32),
            BuiltinObject::Torus => builtin::torus(0.04, 0.015, 64, 32),
        }
    }
}

impl ObjectSpec {
    /// The mesh moved into `B` by `position_m` and `rotation_xyz_deg`; normals turned.
    pub fn place(&self, mut mesh: Mesh) -> Mesh {
        let r = rotation_from_xyz_deg(self.rotation_xyz_deg);
        let t = Vector3::from(self.position_m);
        for p in &mut mesh.positions_m {
            let q = r * Point3::from(*p) + t;
            *p = [q.x, q.y, q.z];
        }
        for n in mesh.normals.iter_mut().flatten() {
            let m = r * Vector3::from(*n);
            *n = [m.x, m.y, m.z];
        }
        mesh
    }
}
