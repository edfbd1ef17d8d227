//! The rig file's physical part, `[world]`: what the digital twin renders and what an
//! exported scene describes. Optional: a rig without it (every real rig, the plain
//! simulated one) parses as before.
//!
//! Frames as in design/image-formation.md: the screen, projector and cameras are fixed
//! in the rig frame `W`; the board, the object and the mirrored sphere in the board
//! frame `B`, which the pan/tilt turns (`world_from_board` from [`PanTiltPhysics`]).
//! Units are in every key: `_m`, `_px`, `_secs`, `_hz`, `_deg` (radians inside: the
//! accessors ending `_rad` convert), `_fraction` for a share of something in [0, 1],
//! `_rel` for other pure numbers. Direction vectors (`normal`, `forward`, `up`) have no
//! unit and need not be normalised.
//!
//! Two steps check a world. [`check_values`] needs only the text (run by
//! `RigFile::parse`): every value on its own and against the rig's devices.
//! [`World::resolve`] needs the rig file's folder (run by `LoadedRig::load`): it loads
//! the object's mesh and checks the geometry (object in the projector's beam, a camera
//! inside the object, the sphere overlapping the object).

mod beam;
mod board;
mod camera;
mod checker;
mod frame;
mod geometry_checks;
mod light_paths;
mod object;
mod pan_tilt;
mod projector;
mod resolve;
mod screen;
mod sphere;
mod values;
mod witness;

#[cfg(test)]
mod tests;

pub use beam::{Beam, BoundingSphere};
pub use board::BoardSpec;
pub use camera::CameraOptics;
pub use frame::{rotation_from_forward_up, rotation_from_xyz_deg};
pub use light_paths::LightPaths;
pub use object::{BuiltinObject, ObjectSpec, ScanSpec};
pub use pan_tilt::PanTiltPhysics;
pub use projector::{Intrinsics, ProjectorPhysics};
pub use resolve::World;
pub use screen::{ScreenPlane, ScreenShape, ScreenSpec};
pub use sphere::{MirrorSphereSpec, SphereMaterial};
pub use values::check_values;
pub use witness::WitnessSpec;

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

fn full_brightness() -> f64 {
    1.0
}

fn identity_colour() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

/// `[world]` and its tables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// The lamp dims by this fraction of its brightness per hour of capture (≥ 0).
    #[serde(default)]
    pub lamp_drift_fraction_per_hour: f64,
    /// The lamp's warm-up time constant from the start of the run (0: none).
    #[serde(default)]
    pub lamp_warmup_secs: f64,
    /// The share of its full brightness the lamp gives at the start of the run.
    #[serde(default = "full_brightness")]
    pub lamp_warmup_start_fraction: f64,
    /// `C`: the twin cameras' RGB per unit of the probe's RGB (rows are camera
    /// channels). The twin's cameras share one colour response and its world's
    /// radiances are in their RGB; a probe (linear, sRGB primaries, as light probes are
    /// published) is seen through `C`, so the object under probe value `Λ` is lit by
    /// `C Λ` and a chart patch of probe colour `v` looks `C v`. Identity when absent.
    /// Entries ≥ 0 (no probe colour may look negative), not singular.
    #[serde(default = "identity_colour")]
    pub camera_from_probe_rel: [[f64; 3]; 3],
    pub screen: ScreenSpec,
    pub projector: ProjectorPhysics,
    /// Optics per camera, keyed by the camera's `name` in `[[cameras]]`; every rig
    /// camera needs an entry. Position and `forward` stay in `[[cameras]]`.
    pub cameras: BTreeMap<String, CameraOptics>,
    #[serde(default)]
    pub pan_tilt: PanTiltPhysics,
    #[serde(default)]
    pub board: BoardSpec,
    pub object: ObjectSpec,
    #[serde(default)]
    pub sphere: Option<MirrorSphereSpec>,
    #[serde(default)]
    pub light_paths: LightPaths,
    /// The frame code's witness card; needed when the rig has `[sync]`.
    #[serde(default)]
    pub witness: Option<WitnessSpec>,
}
