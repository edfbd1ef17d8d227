//! The calibration the twin actually has, written into the vilcap-scene types so that
//! calibration code can be judged against it (`source = twin-truth`).
//!
//! - screen: one `ScreenPlane` per panel (pose = the panel frame, z toward the object)
//!   with the exact homography projector px → plane metres (a pinhole onto a plane is
//!   one), the fold of a corner screen as the projected shared edge, and optionally a
//!   dense map of `s(p)` (the clipped footprint's centroid; NaN off the screen).
//! - screen_flat_field: G(p). projector_response: g's table.
//! - per camera: intrinsics, mixing M and black level L_black(p) (a map), in counts
//!   per second = `counts_per_sec_per_radiance_rel` × the rig's relative radiance;
//!   the colour transform `C` (the world's `camera_from_probe`, unscaled: the region
//!   scales absorb `C`'s scale).

use nalgebra::{Matrix3, Vector3};
use vilcap_scene::calibration::{
    BlackLevel, CalibrationSet, CalibrationSource, CameraCalibration, ColourTransform, FlatField, Fold, Mixing, Pose, Provenance, ScreenGeometry, ScreenPlane, SidecarMap,
    BLACK_LEVEL_FORMAT_VERSION, COLOUR_FORMAT_VERSION, MIXING_FORMAT_VERSION, SCREEN_FORMAT_VERSION,
};

use super::error::{invalid, RigError};
use super::prepared::PreparedRig;
use super::vecm::{inv_point, point};

#[derive(Debug, Clone, PartialEq)]
pub struct TruthOptions {
    pub rig_name: String,
    /// RFC 3339 UTC (given, so the output is deterministic).
    pub created_utc: String,
    pub counts_per_sec_per_radiance_rel: f64,
    /// Also write `s(p)` per projector pixel as a dense map.
    pub dense_screen_map: bool,
}

impl Default for TruthOptions {
    fn default() -> Self {
        TruthOptions { rig_name: "twin".into(), created_utc: "2026-01-01T00:00:00Z".into(), counts_per_sec_per_radiance_rel: 1000.0, dense_screen_map: false }
    }
}

impl PreparedRig {
    /// Projector px → plane metres for panel `k` (the inverse of plane → px,
    /// `K [r1 r2 t]` of projector_from_panel), scaled so that H[2][2] = 1 where possible.
    pub fn panel_homography(&self, k: usize) -> Option<[[f64; 3]; 3]> {
        let pin = &self.world.projector.pinhole;
        let panel = self.world.screen.panels.get(k)?;
        let a = pin.world_from_camera.inverse() * panel.world_from_panel;
        let r = a.rotation.to_rotation_matrix();
        let t = a.translation.vector;
        let kmat = Matrix3::new(pin.fx_px, 0.0, pin.cx_px, 0.0, pin.fy_px, pin.cy_px, 0.0, 0.0, 1.0);
        let h = kmat * Matrix3::from_columns(&[r.matrix().column(0).into_owned(), r.matrix().column(1).into_owned(), t]);
        let inv = h.try_inverse()?;
        let s = if inv[(2, 2)].abs() > 1e-300 { inv[(2, 2)] } else { 1.0 };
        Some([0, 1, 2].map(|i| [0, 1, 2].map(|j| inv[(i, j)] / s)))
    }

    /// The fold of a corner screen: the projected shared edge, sign such that panel 0
    /// is where a x + b y + c ≤ 0.
    pub fn fold_line(&self) -> Option<[f64; 3]> {
        let panels = &self.world.screen.panels;
        if panels.len() != 2 {
            return None;
        }
        let pin = &self.world.projector.pinhole;
        let (p0, p1) = (&panels[0], &panels[1]);
        // Panel 0's vertical edge nearest panel 1's plane.
        let edge_x = [-0.5 * p0.width_m, 0.5 * p0.width_m]
            .into_iter()
            .min_by(|a, b| {
                let d = |x: f64| inv_point(&p1.world_from_panel, point(&p0.world_from_panel, [x, 0.0, 0.0]))[2].abs();
                d(*a).total_cmp(&d(*b))
            })?;
        let a = pin.project(point(&p0.world_from_panel, [edge_x, -0.5 * p0.height_m, 0.0]))?;
        let b = pin.project(point(&p0.world_from_panel, [edge_x, 0.5 * p0.height_m, 0.0]))?;
        let line = Vector3::new(a[0], a[1], 1.0).cross(&Vector3::new(b[0], b[1], 1.0));
        let c0 = pin.project(point(&p0.world_from_panel, [0.0; 3]))?;
        let sign = if line.dot(&Vector3::new(c0[0], c0[1], 1.0)) > 0.0 { -1.0 } else { 1.0 };
        Some([line.x * sign, line.y * sign, line.z * sign])
    }

    /// The true calibration set (validated before it is returned).
    pub fn true_calibration(&self, options: &TruthOptions) -> Result<CalibrationSet, RigError> {
        let k = options.counts_per_sec_per_radiance_rel;
        if !(k.is_finite() && k > 0.0) {
            return Err(invalid("counts_per_sec_per_radiance_rel", k, "must be positive and finite"));
        }
        let fp = &self.footprints;
        let (w, h) = (fp.width_px, fp.height_px);
        let planes = (0..self.world.screen.panels.len())
            .map(|i| {
                let hm = self.panel_homography(i).ok_or_else(|| invalid(format!("screen.panels[{i}]"), i, "panel plane passes through the projector's centre"))?;
                Ok(ScreenPlane { world_from_plane: Pose::from_isometry(&self.world.screen.panels[i].world_from_panel), plane_m_from_projector_px: Some(hm) })
            })
            .collect::<Result<Vec<_>, RigError>>()?;
        let fold = match self.world.screen.panels.len() {
            2 => Some(Fold { line_abc_projector_px: self.fold_line().ok_or_else(|| invalid("screen.panels", 2, "the fold does not project into the projector"))? }),
            _ => None,
        };
        let dense_map = options.dense_screen_map.then(|| {
            let ch = |c: usize| fp.pixels.iter().map(|f| f.map_or(f32::NAN, |f| f.centre_m[c] as f32)).collect::<Vec<f32>>();
            SidecarMap::new(w, h, vec![("X".into(), ch(0)), ("Y".into(), ch(1)), ("Z".into(), ch(2))])
        });
        let screen = ScreenGeometry { format_version: SCREEN_FORMAT_VERSION, projector_width_px: w, projector_height_px: h, planes, fold, dense_map };
        let p = &self.world.projector;
        let m = p.mixing_camera_from_projector.map(|row| row.map(|v| v * k));
        let leak = if p.black_enabled { [0, 1, 2].map(|r| (0..3).map(|c| m[r][c] * p.black_leak_rel[c]).sum::<f64>()) } else { [0.0; 3] };
        let black_map = SidecarMap::new(w, h, (0..3).map(|c| (["R", "G", "B"][c].to_string(), self.gain.iter().map(|g| (g * leak[c]) as f32).collect())).collect());
        let cameras = self
            .world
            .cameras
            .iter()
            .map(|c| {
                let mut cal = CameraCalibration::named(&c.name);
                cal.intrinsics = Some(c.pinhole.intrinsics());
                cal.mixing = Some(Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: m });
                cal.colour = Some(ColourTransform { format_version: COLOUR_FORMAT_VERSION, camera_from_probe: self.world.camera_from_probe });
                cal.black_level = Some(BlackLevel { format_version: BLACK_LEVEL_FORMAT_VERSION, uniform_counts_per_sec_rgb: None, map: Some(black_map.clone()) });
                cal
            })
            .collect();
        let provenance = Provenance {
            created_utc: options.created_utc.clone(),
            software_version: env!("CARGO_PKG_VERSION").into(),
            source: CalibrationSource::TwinTruth,
            inputs: vec![],
            residuals: Default::default(),
        };
        let mut set = CalibrationSet::new(&options.rig_name, provenance);
        set.screen = Some(screen);
        set.screen_flat_field = Some(FlatField::new(w, h, self.gain.iter().map(|g| *g as f32).collect()));
        set.projector_response = Some(p.response.clone());
        set.cameras = cameras;
        set.validate().map_err(|f| RigError::Calibration(f.to_string()))?;
        Ok(set)
    }
}
