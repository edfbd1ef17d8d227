//! `RigWorld`: every physical parameter of the simulated rig, in plain structs. The
//! module doc (mod.rs) describes the default lab rig; `validate` refuses nonsense with
//! the field and the reason.

use std::sync::Arc;

use nalgebra::{Isometry3, Translation3};
use vilcap_scene::calibration::{ProjectorResponse, DRIVE_LEVELS, PROJECTOR_RESPONSE_FORMAT_VERSION};
use vilcap_scene::material::{Material, SpatialMaterial};
use vilcap_scene::mesh::builtin::default_object;
use vilcap_scene::mesh::Mesh;

use super::error::{invalid, RigError};
use super::intercept::InterceptedRect;
use super::vecm::frame;
use crate::geometry::Camera;

/// One flat rectangle of the screen, centred on its frame's origin.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenPanel {
    /// Panel frame: x, y in the surface (y up), z its normal toward the object.
    pub world_from_panel: Isometry3<f64>,
    pub width_m: f64,
    pub height_m: f64,
}

/// The screen's reflectance ρ (Lambertian): a mean times a deterministic, seeded,
/// piecewise-constant texture (two octaves of hashed cells: not smooth, like a real
/// screen's weave and blemishes).
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenReflectance {
    /// ρ averaged over the camera channels (the per-channel ratio is folded into M).
    pub mean_rel: f64,
    /// ρ_c / mean_rel per camera channel: light reflected off the screen a second time
    /// (one wall onto the other) takes this ratio again.
    pub channel_ratio_rel: [f64; 3],
    /// Peak relative deviation; ρ = mean · (1 + amplitude · t), t ∈ [−1, 1].
    pub texture_amplitude_rel: f64,
    pub fine_cell_m: f64,
    pub coarse_cell_m: f64,
    pub seed: u64,
}

/// Light spreading inside the screen: a share of each pixel's light leaves the screen
/// blurred by a Gaussian of σ (metres on the screen, applied in projector pixels at
/// the mean footprint size, within each panel).
#[derive(Debug, Clone, PartialEq)]
pub struct Spreading {
    pub enabled: bool,
    pub fraction_rel: f64,
    pub sigma_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ScreenConfig {
    /// One panel (flat screen) or two (corner screen, panel 0 and panel 1 meeting at
    /// the fold).
    pub panels: Vec<ScreenPanel>,
    pub reflectance: ScreenReflectance,
    pub spreading: Spreading,
}

impl ScreenConfig {
    /// A flat screen `distance_m` from the W origin along +y, facing −y, y up = W +z.
    pub fn flat(width_m: f64, height_m: f64, distance_m: f64) -> ScreenConfig {
        let panel = ScreenPanel {
            world_from_panel: frame([0.0, distance_m, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
            width_m,
            height_m,
        };
        ScreenConfig { panels: vec![panel], reflectance: ScreenReflectance::default(), spreading: Spreading::default() }
    }

    /// A corner screen: two panels of `panel_width_m` meeting at a vertical fold at
    /// (0, `fold_distance_m`, 0), opening toward the object with `opening_angle_rad`
    /// between them (π/2 for a room corner). Panel 0 is on −x, panel 1 on +x.
    pub fn corner(panel_width_m: f64, height_m: f64, fold_distance_m: f64, opening_angle_rad: f64) -> ScreenConfig {
        let (s, c) = (0.5 * opening_angle_rad).sin_cos();
        let up = [0.0, 0.0, 1.0];
        let panels = [-1.0, 1.0]
            .map(|side: f64| {
                // Along the wall away from the fold, and the wall's inward normal.
                let along = [side * s, -c, 0.0];
                let normal = [-side * c, -s, 0.0];
                let centre = [along[0] * 0.5 * panel_width_m, fold_distance_m + along[1] * 0.5 * panel_width_m, 0.0];
                // x = y × z keeps the frame right-handed.
                let x = super::vecm::cross(up, normal);
                ScreenPanel { world_from_panel: frame(centre, x, up, normal), width_m: panel_width_m, height_m }
            })
            .to_vec();
        ScreenConfig { panels, reflectance: ScreenReflectance::default(), spreading: Spreading::default() }
    }
}

impl Default for ScreenReflectance {
    fn default() -> Self {
        ScreenReflectance { mean_rel: 0.85, channel_ratio_rel: [1.0; 3], texture_amplitude_rel: 0.04, fine_cell_m: 0.003, coarse_cell_m: 0.021, seed: 0x5C4EE7 }
    }
}

impl Default for Spreading {
    fn default() -> Self {
        Spreading { enabled: true, fraction_rel: 0.03, sigma_m: 0.004 }
    }
}

/// An oriented box that blocks light and camera rays (a camera or projector body).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxOccluder {
    pub world_from_box: Isometry3<f64>,
    pub half_extents_m: [f64; 3],
}

/// Lens flare: a share of the frame's mean light spread evenly over the projected
/// image (so ∝ G(p) · mean_q M g(v_q)).
#[derive(Debug, Clone, PartialEq)]
pub struct Flare {
    pub enabled: bool,
    pub fraction_rel: f64,
}

/// The projector: a pinhole (OpenCV optical frame, pixel centres at integers) whose
/// pixels each send the same flux at a given drive, so keystone and fall-off follow
/// from the footprint areas.
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectorConfig {
    /// Resolution, intrinsics and `world_from_camera` = world_from_projector.
    pub pinhole: Camera,
    /// g per channel (vilcap-scene table: linear between the 256 entries).
    pub response: ProjectorResponse,
    /// M: camera RGB radiance (relative units, at G = 1) per unit projector response,
    /// rows = camera channels. Never diagonal.
    pub mixing_camera_from_projector: [[f64; 3]; 3],
    /// What a black projector leaks, in projector-response units:
    /// L_black(p) = G(p) · M · leak.
    pub black_leak_rel: [f64; 3],
    pub black_enabled: bool,
    pub flare: Flare,
    pub body: Option<BoxOccluder>,
    /// Pixels whose light a baffle catches before the screen (the frame code's cells,
    /// onto the witness card; intercept.rs): their share of G is gone, their light is
    /// still in the flare. Empty: every pixel reaches the screen.
    pub intercepted: Vec<InterceptedRect>,
}

/// A rig camera: pinhole in W and its body.
#[derive(Debug, Clone, PartialEq)]
pub struct RigCamera {
    pub name: String,
    pub pinhole: Camera,
    pub body: Option<BoxOccluder>,
}

/// The object's reflectance.
#[derive(Clone)]
pub enum RigSurface {
    /// The project's BRDF (uniform or varying over UV; no UVs read (0, 0)).
    Material(Arc<dyn SpatialMaterial + Send + Sync>),
    /// f = ρ/π exactly (form-factor check, board).
    Lambertian { albedo_rel: [f64; 3] },
}

impl std::fmt::Debug for RigSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RigSurface::Material(_) => f.write_str("RigSurface::Material(..)"),
            RigSurface::Lambertian { albedo_rel } => write!(f, "RigSurface::Lambertian({albedo_rel:?})"),
        }
    }
}

/// The object: a mesh in the board frame B, placed per pose by `world_from_board`.
#[derive(Debug, Clone)]
pub struct RigObject {
    pub mesh: Mesh,
    pub surface: RigSurface,
    /// `o_B`, the reference point the probe is mapped from (image-formation.md).
    pub reference_point_board_m: [f64; 3],
}

/// A perfect conductor sphere in W; its reflectance is the exact unpolarised Fresnel
/// of a metal with complex index n + ik per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct MirrorSphere {
    pub centre_m: [f64; 3],
    pub radius_m: f64,
    pub eta: [f64; 3],
    pub kappa: [f64; 3],
}

impl MirrorSphere {
    /// A chrome ball (n, k of chromium near 620, 540, 460 nm, rounded).
    pub fn chrome(centre_m: [f64; 3], radius_m: f64) -> MirrorSphere {
        MirrorSphere { centre_m, radius_m, eta: [3.2, 3.1, 2.6], kappa: [3.3, 3.3, 3.2] }
    }
}

/// The fiducial board: a Lambertian rectangle in B (z its normal), lit by the screen
/// like the object and occluding; its grey albedo is its print.
#[derive(Debug, Clone, PartialEq)]
pub struct BoardPlane {
    pub board_from_plane: Isometry3<f64>,
    pub half_width_m: f64,
    pub half_height_m: f64,
    pub print: BoardPrint,
}

/// What is printed on the board, in the plane's (x, y).
#[derive(Debug, Clone, PartialEq)]
pub enum BoardPrint {
    Uniform { albedo_rel: f64 },
    Tags(TagGridPrint),
}

/// A grid of square tags centred on the plane's origin, tags facing +z, tag `k` in row
/// `k / cols` (row 0 at the +y edge) and column `k % cols` (column 0 at −x); each tag's
/// black square is `cells_per_side` cells a side, its cell (0, 0) at the top-left seen
/// from +z. Exact: a point's albedo is the cell it lies in.
#[derive(Debug, Clone, PartialEq)]
pub struct TagGridPrint {
    pub rows: u32,
    pub cols: u32,
    pub tag_size_m: f64,
    pub tag_gap_m: f64,
    pub cells_per_side: u32,
    /// Per tag, its black square's cells row-major (true: ink).
    pub ink_cells: Vec<Vec<bool>>,
    pub paper_rel: f64,
    pub ink_rel: f64,
}

/// Point samples per side of a rectangle whose mean albedo is asked for.
pub const PRINT_MEAN_SAMPLES_PER_AXIS: u32 = 32;

impl TagGridPrint {
    fn albedo_at(&self, x_m: f64, y_m: f64) -> f64 {
        let pitch = self.tag_size_m + self.tag_gap_m;
        let extent = |n: u32| f64::from(n) * pitch - self.tag_gap_m;
        let (w, h) = (extent(self.cols), extent(self.rows));
        // From the grid's top-left corner, along the rows and down the columns.
        let locate = |g: f64, count: u32| -> Option<(usize, u32)> {
            let k = (g / pitch).floor();
            let within = g - k * pitch;
            (k >= 0.0 && k < f64::from(count) && within < self.tag_size_m)
                .then(|| (k as usize, ((within / self.tag_size_m * f64::from(self.cells_per_side)) as u32).min(self.cells_per_side - 1)))
        };
        match (locate(h / 2.0 - y_m, self.rows), locate(x_m + w / 2.0, self.cols)) {
            (Some((r, cy)), Some((c, cx))) => {
                let ink = self.ink_cells.get(r * self.cols as usize + c).and_then(|t| t.get((cy * self.cells_per_side + cx) as usize)).copied().unwrap_or(false);
                if ink { self.ink_rel } else { self.paper_rel }
            }
            _ => self.paper_rel,
        }
    }
}

impl BoardPlane {
    /// A plate of one albedo.
    pub fn uniform(board_from_plane: Isometry3<f64>, half_width_m: f64, half_height_m: f64, albedo_rel: f64) -> BoardPlane {
        BoardPlane { board_from_plane, half_width_m, half_height_m, print: BoardPrint::Uniform { albedo_rel } }
    }

    /// The albedo at plane point (x, y), as a camera sample or a ray sees it.
    pub fn albedo_at(&self, x_m: f64, y_m: f64) -> f64 {
        match &self.print {
            BoardPrint::Uniform { albedo_rel } => *albedo_rel,
            BoardPrint::Tags(t) => t.albedo_at(x_m, y_m),
        }
    }

    /// The mean albedo over the plane rectangle [x0, x1] × [y0, y1]: exact for a uniform
    /// plate, else the mean of `PRINT_MEAN_SAMPLES_PER_AXIS`² point samples at the
    /// centres of an even grid.
    pub fn mean_albedo(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
        match &self.print {
            BoardPrint::Uniform { albedo_rel } => *albedo_rel,
            BoardPrint::Tags(t) => {
                let n = PRINT_MEAN_SAMPLES_PER_AXIS;
                let at = |a: f64, b: f64, k: u32| a + (b - a) * (f64::from(k) + 0.5) / f64::from(n);
                let sum: f64 = (0..n).flat_map(|j| (0..n).map(move |i| (i, j))).map(|(i, j)| t.albedo_at(at(x0, x1, i), at(y0, y1, j))).sum();
                sum / f64::from(n * n)
            }
        }
    }

    fn validate_print(&self) -> Result<(), String> {
        let fraction = |v: f64| v.is_finite() && (0.0..=1.0).contains(&v);
        match &self.print {
            BoardPrint::Uniform { albedo_rel } if fraction(*albedo_rel) => Ok(()),
            BoardPrint::Uniform { albedo_rel } => Err(format!("albedo {albedo_rel} is not in [0, 1]")),
            BoardPrint::Tags(t) => {
                if !(fraction(t.paper_rel) && fraction(t.ink_rel)) {
                    return Err(format!("paper {} and ink {} must be in [0, 1]", t.paper_rel, t.ink_rel));
                }
                if !(t.tag_size_m > 0.0 && t.tag_gap_m >= 0.0 && t.cells_per_side > 0) {
                    return Err("tags need a positive size, a gap ≥ 0 and cells".into());
                }
                let cells = (t.cells_per_side * t.cells_per_side) as usize;
                if t.ink_cells.len() != (t.rows * t.cols) as usize || t.ink_cells.iter().any(|c| c.len() != cells) {
                    return Err(format!("{} tags' cells for a {} × {} grid of {cells} cells each", t.ink_cells.len(), t.rows, t.cols));
                }
                Ok(())
            }
        }
    }
}

/// Switches for light paths beyond the direct one, and the path depth: the number of
/// reflections between the projector and the camera. Depth 1 is screen → surface →
/// camera (and screen → mirror → camera); a corner screen's walls lighting each other
/// (interwall.rs) add depths 2 … `path_depth` (screen → screen → … → surface); the
/// room (room.rs) adds screen → room (→ room …) → surface, mirror or camera, with
/// `path_depth − 1` room reflections; the board's bounce (board_bounce.rs) adds screen →
/// board → surface. The object's own interreflection is not modelled: `validate`
/// refuses it when on.
#[derive(Debug, Clone, PartialEq)]
pub struct LightPaths {
    pub corner_interreflection: bool,
    pub object_interreflection: bool,
    pub board_bounce: bool,
    /// The room around the rig, `None`: black.
    pub room: Option<RoomBounce>,
    pub path_depth: u32,
}

/// The room as a diffuse enclosure (room.rs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoomBounce {
    /// Mean diffuse reflectance of its surfaces, in [0, 0.95].
    pub reflectance_rel: f64,
    /// Inner surface area, m².
    pub area_m2: f64,
}

impl Default for LightPaths {
    fn default() -> Self {
        LightPaths { corner_interreflection: false, object_interreflection: false, board_bounce: false, room: None, path_depth: 1 }
    }
}

impl LightPaths {
    /// Wall-to-wall reflections each frame's screen light takes (0 without them).
    pub fn wall_bounces(&self, panels: usize) -> u32 {
        if self.corner_interreflection && panels == 2 { self.path_depth.saturating_sub(1) } else { 0 }
    }
}

#[derive(Debug, Clone)]
pub struct RigWorld {
    pub screen: ScreenConfig,
    pub projector: ProjectorConfig,
    pub cameras: Vec<RigCamera>,
    pub object: Option<RigObject>,
    pub mirror_sphere: Option<MirrorSphere>,
    pub board: Option<BoardPlane>,
    pub light_paths: LightPaths,
    /// `C`: the cameras' RGB (the world's radiances are in it) per unit of the probe's
    /// RGB. The twin's cameras share it; the true calibration's colour transform.
    pub camera_from_probe: [[f64; 3]; 3],
}

/// The identity colour transform: a probe already in the cameras' RGB.
pub const IDENTITY_COLOUR: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The deepest path the twin renders (each wall-to-wall order is one more frame-sized pass).
pub const MAX_PATH_DEPTH: u32 = 8;

/// A response with a dead zone then a power law per channel:
/// g(v) = (max(v − dead, 0) / (1 − dead))^γ_c, tabulated at k/255.
pub fn knee_response(dead_zone_rel: f64, gamma: [f64; 3]) -> ProjectorResponse {
    let table = |g: f64| (0..DRIVE_LEVELS).map(|k| ((k as f64 / 255.0 - dead_zone_rel).max(0.0) / (1.0 - dead_zone_rel)).powf(g)).collect();
    ProjectorResponse { format_version: PROJECTOR_RESPONSE_FORMAT_VERSION, red_rel: table(gamma[0]), green_rel: table(gamma[1]), blue_rel: table(gamma[2]) }
}

/// A body box behind a pinhole's centre (the lens at the front face).
pub fn body_behind(pinhole: &Camera, half_extents_m: [f64; 3]) -> BoxOccluder {
    let back = Isometry3::from_parts(Translation3::new(0.0, 0.0, -half_extents_m[2] - 0.005), nalgebra::UnitQuaternion::identity());
    BoxOccluder { world_from_box: pinhole.world_from_camera * back, half_extents_m }
}

impl RigWorld {
    /// The default rig with a camera at `eye_m` of the given size looking at W's origin.
    pub fn default_camera(name: &str, width_px: u32, height_px: u32, fov_y_rad: f64, eye_m: [f64; 3]) -> Result<RigCamera, RigError> {
        let pinhole = Camera::look_at(width_px, height_px, fov_y_rad, eye_m, [0.0; 3], [0.0, 0.0, 1.0])?;
        let body = Some(body_behind(&pinhole, [0.035, 0.035, 0.06]));
        Ok(RigCamera { name: name.into(), pinhole, body })
    }

    /// The default projector at another resolution (same field of view and pose).
    pub fn default_projector(width_px: u32, height_px: u32) -> Result<ProjectorConfig, RigError> {
        // Above and behind the object, aimed at the screen centre; f = 1000 px at 768
        // rows overscans the default screen on every side (margins miss the screen).
        let fov_y_rad = 2.0 * (384.0f64 / 1000.0).atan();
        let pinhole = Camera::look_at(width_px, height_px, fov_y_rad, [0.0, -0.3, 0.45], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])?;
        let body = Some(body_behind(&pinhole, [0.15, 0.06, 0.12]));
        Ok(ProjectorConfig {
            pinhole,
            response: knee_response(2.5 / 255.0, [2.2, 2.35, 2.05]),
            // A DLP's primaries seen by an RGB camera: strong cross-talk, not diagonal.
            mixing_camera_from_projector: [[0.92, 0.18, 0.03], [0.12, 1.0, 0.14], [0.02, 0.11, 0.86]],
            black_leak_rel: [1.0 / 900.0, 1.0 / 1000.0, 1.0 / 800.0],
            black_enabled: true,
            flare: Flare { enabled: true, fraction_rel: 0.004 },
            body,
            intercepted: Vec::new(),
        })
    }

    /// The default world without the camera bodies and frame-dependent screen terms:
    /// what the analytic checks start from.
    pub fn bare() -> RigWorld {
        let mut w = RigWorld::default();
        w.screen.spreading.enabled = false;
        w.projector.black_enabled = false;
        w.projector.flare.enabled = false;
        for c in &mut w.cameras {
            c.body = None;
        }
        w
    }

    pub fn validate(&self) -> Result<(), RigError> {
        let finite_pos = |field: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(invalid(field, v, "must be positive and finite")) };
        match self.screen.panels.len() {
            1 | 2 => {}
            n => return Err(invalid("screen.panels", n, "a screen has one panel (flat) or two (corner)")),
        }
        for (i, p) in self.screen.panels.iter().enumerate() {
            finite_pos(&format!("screen.panels[{i}].width_m"), p.width_m)?;
            finite_pos(&format!("screen.panels[{i}].height_m"), p.height_m)?;
            if !p.world_from_panel.to_homogeneous().iter().all(|x| x.is_finite()) {
                return Err(invalid(format!("screen.panels[{i}].world_from_panel"), "non-finite", "pose must be finite"));
            }
        }
        let r = &self.screen.reflectance;
        if !(r.mean_rel > 0.0 && r.mean_rel * (1.0 + r.texture_amplitude_rel.abs()) <= 1.0) {
            return Err(invalid("screen.reflectance.mean_rel", r.mean_rel, "reflectance must be in (0, 1] including the texture's peak"));
        }
        if !(r.texture_amplitude_rel >= 0.0 && r.texture_amplitude_rel < 1.0) {
            return Err(invalid("screen.reflectance.texture_amplitude_rel", r.texture_amplitude_rel, "must be in [0, 1)"));
        }
        finite_pos("screen.reflectance.fine_cell_m", r.fine_cell_m)?;
        finite_pos("screen.reflectance.coarse_cell_m", r.coarse_cell_m)?;
        let s = &self.screen.spreading;
        if !(s.fraction_rel >= 0.0 && s.fraction_rel <= 1.0) {
            return Err(invalid("screen.spreading.fraction_rel", s.fraction_rel, "must be in [0, 1]"));
        }
        finite_pos("screen.spreading.sigma_m", s.sigma_m)?;
        let p = &self.projector;
        p.response.validate().map_err(|f| invalid("projector.response", "table", f.to_string()))?;
        let m = nalgebra::Matrix3::from_fn(|r, c| p.mixing_camera_from_projector[r][c]);
        if !m.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(invalid("projector.mixing_camera_from_projector", p.mixing_camera_from_projector, "entries must be finite and ≥ 0 (light adds)"));
        }
        let off_diagonal = (0..3).any(|r| (0..3).any(|c| r != c && m[(r, c)] != 0.0));
        if !off_diagonal || m.try_inverse().is_none() {
            return Err(invalid("projector.mixing_camera_from_projector", p.mixing_camera_from_projector, "must be invertible and not diagonal (a real projector's primaries cross-talk)"));
        }
        if !p.black_leak_rel.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(invalid("projector.black_leak_rel", p.black_leak_rel, "must be finite and ≥ 0"));
        }
        if !(p.flare.fraction_rel.is_finite() && p.flare.fraction_rel >= 0.0) {
            return Err(invalid("projector.flare.fraction_rel", p.flare.fraction_rel, "must be finite and ≥ 0"));
        }
        for (i, r) in p.intercepted.iter().enumerate() {
            r.validate(&format!("projector.intercepted[{i}]"))?;
        }
        let boxes = p.body.iter().map(|b| ("projector.body".to_string(), b)).chain(self.cameras.iter().enumerate().filter_map(|(i, c)| c.body.as_ref().map(|b| (format!("cameras[{i}].body"), b))));
        for (name, b) in boxes {
            if !b.half_extents_m.iter().all(|h| h.is_finite() && *h > 0.0) {
                return Err(invalid(format!("{name}.half_extents_m"), b.half_extents_m, "must be positive and finite"));
            }
        }
        if let Some(o) = &self.object {
            if o.mesh.triangles.is_empty() {
                return Err(invalid("object.mesh", "0 triangles", "the object needs triangles (or set object = None)"));
            }
            if let RigSurface::Lambertian { albedo_rel } = &o.surface {
                if !albedo_rel.iter().all(|a| (0.0..=1.0).contains(a)) {
                    return Err(invalid("object.surface.albedo_rel", albedo_rel, "must be in [0, 1]"));
                }
            }
        }
        if let Some(sp) = &self.mirror_sphere {
            finite_pos("mirror_sphere.radius_m", sp.radius_m)?;
            if !sp.centre_m.iter().all(|c| c.is_finite()) {
                return Err(invalid("mirror_sphere.centre_m", sp.centre_m, "must be finite"));
            }
            if !sp.eta.iter().chain(&sp.kappa).all(|v| v.is_finite() && *v > 0.0) {
                return Err(invalid("mirror_sphere.eta/kappa", (sp.eta, sp.kappa), "a metal's n and k are positive"));
            }
        }
        if let Some(b) = &self.board {
            finite_pos("board.half_width_m", b.half_width_m)?;
            finite_pos("board.half_height_m", b.half_height_m)?;
            b.validate_print().map_err(|e| invalid("board.print", "print", e))?;
        }
        let lp = &self.light_paths;
        if !(1..=MAX_PATH_DEPTH).contains(&lp.path_depth) {
            return Err(invalid("light_paths.path_depth", lp.path_depth, format!("a path has 1 ..= {MAX_PATH_DEPTH} reflections")));
        }
        if lp.corner_interreflection && lp.path_depth < 2 {
            return Err(invalid("light_paths.path_depth", lp.path_depth, "one wall lighting the other is a path of depth 2: corner_interreflection needs path_depth ≥ 2"));
        }
        let c = nalgebra::Matrix3::from_fn(|r, k| self.camera_from_probe[r][k]);
        if self.camera_from_probe.iter().flatten().any(|v| !(v.is_finite() && *v >= 0.0))
            || !(vilcap_scene::calibration::condition_number(&c) <= vilcap_scene::calibration::MAX_CONDITION_NUMBER)
        {
            return Err(invalid("camera_from_probe", format!("{:?}", self.camera_from_probe), "entries must be finite and ≥ 0, the matrix not singular"));
        }
        if lp.object_interreflection {
            return Err(RigError::NotModelled("object_interreflection"));
        }
        if lp.board_bounce && self.board.is_none() {
            return Err(invalid("light_paths.board_bounce", "on", "the board's bounce needs a board"));
        }
        if lp.board_bounce && lp.path_depth < 2 {
            return Err(invalid("light_paths.path_depth", lp.path_depth, "screen → board → object is a path of depth 2: board_bounce needs path_depth ≥ 2"));
        }
        if let Some(room) = &lp.room {
            if !(0.0..=0.95).contains(&room.reflectance_rel) {
                return Err(invalid("light_paths.room.reflectance_rel", room.reflectance_rel, "must be in [0, 0.95]"));
            }
            if !(room.area_m2.is_finite() && room.area_m2 > 0.0) {
                return Err(invalid("light_paths.room.area_m2", room.area_m2, "must be positive and finite"));
            }
            if lp.path_depth < 2 {
                return Err(invalid("light_paths.path_depth", lp.path_depth, "light off the room is a path of depth 2: the room needs path_depth ≥ 2"));
            }
        }
        Ok(())
    }

    /// The occluder boxes: camera bodies and the projector's.
    pub fn occluders(&self) -> Vec<BoxOccluder> {
        self.projector.body.iter().chain(self.cameras.iter().filter_map(|c| c.body.as_ref())).cloned().collect()
    }
}

impl Default for RigWorld {
    fn default() -> Self {
        // Built from constants that are valid by construction; the unwraps cannot fail
        // (look_at refuses only a zero fov or a target at the eye).
        let projector = RigWorld::default_projector(1024, 768).expect("default projector is valid");
        let fov = 2.0 * (384.0f64 / 3000.0).atan();
        let cameras = vec![
            RigWorld::default_camera("cam0", 1024, 768, fov, [0.35, 0.92, -0.25]).expect("default camera is valid"),
            RigWorld::default_camera("cam1", 1024, 768, fov, [-0.35, 0.92, 0.25]).expect("default camera is valid"),
        ];
        let material = Material::new([0.55, 0.45, 0.35], [0.04; 3], 0.25).expect("default material is valid");
        let object = RigObject { mesh: default_object(), surface: RigSurface::Material(Arc::new(material)), reference_point_board_m: [0.0; 3] };
        RigWorld {
            screen: ScreenConfig::flat(1.22, 0.91, 1.0),
            projector,
            cameras,
            object: Some(object),
            mirror_sphere: None,
            board: None,
            light_paths: LightPaths::default(),
            camera_from_probe: IDENTITY_COLOUR,
        }
    }
}

