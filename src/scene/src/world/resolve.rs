//! A world made ready for use: the object's mesh loaded (relative to the rig file's
//! folder) or built, validated, placed in the board frame, and the geometry checked.

use super::beam::BoundingSphere;
use super::checker::Checker;
use super::geometry_checks::check_geometry;
use super::object::BuiltinObject;
use super::WorldSpec;
use crate::input_error::{InputError, InputErrorKind as K};
use crate::material::Material;
use crate::mesh::{load_mesh, perturb, repair, validate, Mesh, MeshError, MeshRequirements};
use crate::rig::RigFile;
use nalgebra::Isometry3;
use std::path::Path;

/// The object's surface maps are parameterised by UV and its triangle rings need a
/// manifold (mesh/validate.rs): what the SLF core will ask of the scan copy.
pub const OBJECT_MESH_REQUIREMENTS: MeshRequirements = MeshRequirements { needs_uvs: true, allow_non_manifold: false };

#[derive(Debug, Clone, PartialEq)]
pub struct World {
    pub spec: WorldSpec,
    /// The true object in the board frame `B` (placed by `position_m`, `rotation_xyz_deg`).
    pub object_mesh: Mesh,
    /// `builtin:<name>`, or the mesh file's path as opened.
    pub object_source: String,
    pub object_material: Material,
    /// In `B`.
    pub object_bounds: BoundingSphere,
}

impl World {
    /// Load, validate and check `spec` (already through `check_values`). `folder` is the
    /// rig file's; `None` (an embedded rig) allows only built-in objects.
    pub fn resolve(spec: &WorldSpec, rig: &RigFile, folder: Option<&Path>, text: &str, source: &str) -> Result<World, InputError> {
        let c = Checker { text, source };
        let t = "world.object";
        let o = &spec.object;
        let (mesh, object_source) = match (&o.mesh_file, &o.builtin) {
            (Some(file), _) => {
                let Some(folder) = folder else {
                    return Err(c.err(K::MissingFile, t, "mesh_file", "an embedded rig has no folder to find a mesh file in; use `builtin`"));
                };
                let path = folder.join(file);
                if !path.exists() {
                    return Err(c.err(K::MissingFile, t, "mesh_file", format!("mesh file {} does not exist", path.display())));
                }
                let loaded = load_mesh(&path).map_err(|e| mesh_fault(&c, e))?;
                (loaded.mesh, path.display().to_string())
            }
            (None, Some(name)) => {
                let Some(b) = BuiltinObject::from_name(name) else {
                    return Err(c.err(K::InvalidValue, t, "builtin", format!("`{name}` is not a built-in object")));
                };
                (b.mesh(), format!("builtin:{name}"))
            }
            (None, None) => return Err(c.err(K::MissingKey, t, "mesh_file", "the object needs mesh_file or builtin")),
        };
        let (mesh, _report) = repair(mesh);
        validate(&mesh, &OBJECT_MESH_REQUIREMENTS).map_err(|e| mesh_fault(&c, e.in_file(&object_source)))?;
        let mesh = o.place(mesh);
        let object_material = Material::new(o.albedo_fraction, o.f0_fraction, o.ggx_alpha_rel)
            .map_err(|e| c.err(K::InvalidValue, t, "ggx_alpha_rel", e.to_string()))?;
        let Some(object_bounds) = BoundingSphere::of(&mesh) else {
            return Err(mesh_fault(&c, MeshError::Empty { after_repair: true }.in_file(&object_source)));
        };
        check_geometry(&c, spec, rig, &object_bounds)?;
        Ok(World { spec: spec.clone(), object_mesh: mesh, object_source, object_material, object_bounds })
    }

    /// The copy the capture is given (`[world.object.scan]`), or the true mesh.
    pub fn scan_mesh(&self) -> Result<Mesh, MeshError> {
        match &self.spec.object.scan {
            Some(s) => perturb(&self.object_mesh, &s.perturb_spec()),
            None => Ok(self.object_mesh.clone()),
        }
    }

    /// The board's pose for encoder angles (`[world.pan_tilt]`'s kinematics).
    pub fn world_from_board(&self, pan_rad: f64, tilt_rad: f64) -> Isometry3<f64> {
        self.spec.pan_tilt.kinematics().world_from_board(pan_rad, tilt_rad)
    }
}

/// A mesh fault as a fault of `world.object.mesh_file`, keeping the mesh's category.
fn mesh_fault(c: &Checker, e: MeshError) -> InputError {
    let kind = e.kind();
    c.err(kind, "world.object", "mesh_file", format!("mesh refused: {e}"))
}
