//! `PreparedRig`: a validated world with what every frame and pose reuses (the object's
//! BVH, the projector footprints, the flat field G).

use std::sync::Arc;

use nalgebra::Isometry3;

use super::error::RigError;
use super::radiance::{flat_field, screen_radiance_with, DriveFrame, ScreenRadiance, ScreenTables};
use super::screen::{compute_footprints, ScreenFootprints};
use super::vecm::{normalized, point, sub};
use super::transport::GeometryTree;
use super::world::RigWorld;
use crate::geometry::Bvh;

#[derive(Debug)]
pub struct PreparedRig {
    pub(crate) world: RigWorld,
    pub(crate) bvh: Option<Bvh>,
    pub(crate) footprints: Arc<ScreenFootprints>,
    pub(crate) gain: Vec<f64>,
    /// What every frame's L_s reuses (radiance.rs).
    pub(crate) screen_tables: ScreenTables,
    /// The frame-independent screen tree of the transport cache, built on first use.
    pub(crate) geometry: std::sync::OnceLock<GeometryTree>,
}

impl PreparedRig {
    /// Validates the world and builds the BVH and footprints.
    pub fn new(world: RigWorld) -> Result<PreparedRig, RigError> {
        world.validate()?;
        let bvh = world.object.as_ref().map(|o| Bvh::build(&o.mesh)).transpose()?;
        let footprints = Arc::new(compute_footprints(&world));
        let gain = flat_field(&world, &footprints);
        let screen_tables = ScreenTables::new(&world, &footprints, &gain);
        Ok(PreparedRig { world, bvh, footprints, gain, screen_tables, geometry: std::sync::OnceLock::new() })
    }

    /// The screen's geometry tree (transport.rs), built once per rig on first use.
    pub fn geometry_tree(&self) -> &GeometryTree {
        self.geometry.get_or_init(|| GeometryTree::build(&self.world, &self.footprints))
    }

    pub fn world(&self) -> &RigWorld {
        &self.world
    }

    pub fn footprints(&self) -> &Arc<ScreenFootprints> {
        &self.footprints
    }

    /// G(p), row-major (0 off the screen).
    pub fn flat_field(&self) -> &[f64] {
        &self.gain
    }

    /// L_s of a drive frame (radiance.rs).
    pub fn screen_radiance(&self, frame: &DriveFrame) -> Result<ScreenRadiance, RigError> {
        screen_radiance_with(&self.world, &self.footprints, &self.gain, &self.screen_tables, frame)
    }

    /// Rig-ideal: the intended screen radiance per projector pixel.
    pub fn intended_radiance(&self, radiance_rel: Vec<[f64; 3]>) -> Result<ScreenRadiance, RigError> {
        ScreenRadiance::intended(self.footprints.clone(), radiance_rel)
    }

    /// Rig-ideal from a probe (board-frame directions, R_env = I): pixel p shows the
    /// probe's radiance toward ω_B(p) = R_tᵀ normalise(s(p) − o_t), o_t = R_t o_B + c_t.
    pub fn probe_radiance(&self, probe: &dyn Fn([f64; 3]) -> [f64; 3], world_from_board: &Isometry3<f64>) -> Result<ScreenRadiance, RigError> {
        let o_b = self.world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m);
        let o_t = point(world_from_board, o_b);
        let radiance = self
            .footprints
            .pixels
            .iter()
            .map(|f| match f.as_ref().and_then(|f| normalized(sub(f.centre_m, o_t))) {
                Some(r) => probe(super::vecm::inv_vector(world_from_board, r)),
                None => [0.0; 3],
            })
            .collect();
        self.intended_radiance(radiance)
    }
}
