//! What one composed frame depends on: the rig's colour inverse per region, the levels,
//! and the pose.

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3};
use thiserror::Error;
use vilcap_scene::calibration::{Channel, ColourTransform, Mixing, ProjectorResponse};

use crate::levels::{LevelRange, Showable, ShowableError};

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ComposeError {
    #[error("mixing (camera_from_projector): singular, so M⁻¹ does not exist")]
    SingularMixing,
    #[error("region_scales: {found} scales for {regions} regions")]
    RegionCount { found: usize, regions: usize },
    #[error("region_scales: region {region} has scale {scale}; scales are positive and finite")]
    RegionScale { region: usize, scale: f64 },
    #[error("regions: a {columns} × {rows} grid does not fit a {width} × {height} projector")]
    Regions { columns: u32, rows: u32, width: u32, height: u32 },
    #[error("screen flat field is {width} × {height}, the projector {projector_width} × {projector_height}")]
    FlatFieldSize { width: u32, height: u32, projector_width: u32, projector_height: u32 },
    #[error("{what}: {found} values for {expected}")]
    Length { what: &'static str, found: usize, expected: usize },
    #[error("probe mip chain is empty or a level is not width × height")]
    Mips,
    #[error(transparent)]
    Response(#[from] ShowableError),
}

/// `D⁻¹ S_l M⁻¹ C` for one region: probe RGB → projector primaries in showable units
/// (`ĝ`, full drive = 1) at `G = 1`; `D` the diagonal of `g(1) − g(0)` per primary,
/// since `M` mixes the response `g` itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionColour {
    pub primaries_from_probe: [[f32; 3]; 3],
}

#[derive(Debug, Clone, PartialEq)]
pub struct ComposeSetup {
    pub showable: Showable,
    pub range: LevelRange,
    pub regions: Vec<RegionColour>,
}

impl ComposeSetup {
    /// From the calibrated mixing `M` (camera counts/s per unit response), the
    /// projector's response `g`, the camera-from-probe colour transform `C` (identity
    /// when none), and `S_l` per region (camera counts/s that a level value of 1 stands
    /// for).
    pub fn new(
        mixing: &Mixing,
        response: &ProjectorResponse,
        colour: Option<&ColourTransform>,
        scales_counts_per_sec: &[f64],
        range: LevelRange,
    ) -> Result<ComposeSetup, ComposeError> {
        let showable = Showable::from_response(response)?;
        let span = [Channel::Red, Channel::Green, Channel::Blue].map(|c| {
            let t = response.table(c);
            t[t.len() - 1] - t[0]
        });
        let d_inv = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0 / span[0], 1.0 / span[1], 1.0 / span[2]));
        let m = Matrix3::from_fn(|r, c| mixing.camera_from_projector[r][c]);
        let m_inv = m.try_inverse().ok_or(ComposeError::SingularMixing)?;
        let c = colour.map_or_else(Matrix3::identity, |t| Matrix3::from_fn(|r, k| t.camera_from_probe[r][k]));
        let regions = scales_counts_per_sec
            .iter()
            .enumerate()
            .map(|(region, &scale)| {
                if !(scale.is_finite() && scale > 0.0) {
                    return Err(ComposeError::RegionScale { region, scale });
                }
                let a = d_inv * m_inv * c * scale;
                Ok(RegionColour { primaries_from_probe: [0, 1, 2].map(|r| [0, 1, 2].map(|k| a[(r, k)] as f32)) })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ComposeSetup { showable, range, regions })
    }
}

/// The pose, as the shader takes it: one rotation from the rig frame to the probe frame
/// (`R_env R_tᵀ`) and the object's reference point `o_t` in the rig frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FramePose {
    pub probe_from_world: [[f32; 3]; 3],
    pub object_point_world_m: [f32; 3],
}

impl FramePose {
    pub fn new(world_from_board: &Isometry3<f64>, object_point_board_m: Point3<f64>, probe_from_board: &Rotation3<f64>) -> FramePose {
        let r = probe_from_board * world_from_board.rotation.to_rotation_matrix().inverse();
        let o = world_from_board * object_point_board_m;
        FramePose { probe_from_world: [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[(i, j)] as f32)), object_point_world_m: [o.x as f32, o.y as f32, o.z as f32] }
    }
}
