//! The twin scene the multiplexing figures are measured on: the lab rig with a smaller
//! projector and one close-up camera, a glossy object, the screen cut into
//! `REGION_COLUMNS` vertical regions, and two HDR levels of drive patterns.
//!
//! Every unknown `i_{l,L}` (region `l` lit alone with level `L`'s pattern) is rendered
//! once, as is the black projector and the highlight regime's sun. The renderer is
//! linear in the screen radiance and, with flare and spreading off, the screen is
//! exactly `G M g(v) + L_black`, so a frame's image is the black image plus the sum of
//! the components it shows: frames are built from these renders, never re-rendered.
//!
//! One camera channel (green) is used throughout, for a mono sensor: the figures are
//! about noise and designs, which one channel shows as well as three.

use nalgebra::Isometry3;
use vilcap_illumination::compose::RegionGrid;
use vilcap_scene::material::Material;
use vilcap_twin::rig::{DriveFrame, PreparedRig, RigRenderOptions, RigSurface, RigWorld, ScreenRadiance};

/// Vertical regions of the projector image: seven, one S-matrix block (m = 7).
pub const REGION_COLUMNS: u32 = 7;
/// The levels of the unknowns: a base level and a top level.
pub const LEVEL_MIN: i32 = 0;
pub const LEVEL_MAX: i32 = 1;
/// The region whose top level holds the sun in the highlight regime.
pub const SUN_REGION: usize = 2;
/// The projector, shrunk from the lab's 1024 × 768 (same field of view and pose) so the
/// sixteen component frames render quickly.
pub const PROJECTOR_PX: (u32, u32) = (256, 192);
/// The camera: where the lab's cam0 stands, with a long lens so that the 40 mm object
/// fills the frame (about 1.1 × 10⁵ object pixels).
pub const CAMERA_PX: u32 = 400;
pub const CAMERA_FOCAL_PX: f64 = 4700.0;
pub const CAMERA_EYE_M: [f64; 3] = [0.35, 0.92, -0.25];
/// A glossy dielectric (GGX α = 0.04): the sun's reflection on it is a highlight far
/// brighter than the diffuse light of the sparse top level.
pub const OBJECT_ALBEDO: [f64; 3] = [0.024, 0.02, 0.016];
pub const OBJECT_F0: [f64; 3] = [0.04; 3];
pub const OBJECT_ALPHA: f64 = 0.04;
/// The sun's radius, projector pixels.
pub const SUN_RADIUS_PX: f64 = 15.0;
/// The top level's patches: values just above the base level's range, so a small
/// share of the top level's full scale (g(0.3) ≈ 0.05), where the sun is all of it.
pub const TOP_PATCH_DRIVE: f64 = 0.35;
/// Mean drives of the dense patterns (±0.15).
pub const BASE_DRIVE: f64 = 0.3;
pub const TOP_DENSE_DRIVE: f64 = 0.5;

/// Green: the one camera channel the figures use.
const CHANNEL: usize = 1;

/// The lab rig as the figures use it: flare and screen spreading off (so frames add
/// exactly), black light on (it is in every frame and is what black frames measure).
pub fn world() -> Result<RigWorld, String> {
    let mut world = RigWorld::default();
    world.projector = RigWorld::default_projector(PROJECTOR_PX.0, PROJECTOR_PX.1).map_err(|e| e.to_string())?;
    world.projector.flare.enabled = false;
    world.screen.spreading.enabled = false;
    let fov_y_rad = 2.0 * (0.5 * f64::from(CAMERA_PX) / CAMERA_FOCAL_PX).atan();
    world.cameras = vec![RigWorld::default_camera("multiplex", CAMERA_PX, CAMERA_PX, fov_y_rad, CAMERA_EYE_M).map_err(|e| e.to_string())?];
    let material = Material::new(OBJECT_ALBEDO, OBJECT_F0, OBJECT_ALPHA).map_err(|e| e.to_string())?;
    let object = world.object.as_mut().ok_or("the lab rig has no object")?;
    object.surface = RigSurface::Material(std::sync::Arc::new(material));
    Ok(world)
}

/// Normalised projector coordinates of pixel `i` (pixel centres in (0, 1)).
fn uv(i: usize, width: u32, height: u32) -> (f64, f64) {
    let (x, y) = ((i % width as usize) as f64, (i / width as usize) as f64);
    ((x + 0.5) / f64::from(width), (y + 0.5) / f64::from(height))
}

/// What a component's region shows (white drive, all three primaries alike), at full
/// scale. The base level is a dense sky. The top level is what an HDR split leaves
/// above the base level's range: a bright overcast sky (dense), or a clear sky whose
/// top level is a few faint patches (sparse) and, in `SUN_REGION`, the sun at full
/// drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    Base,
    TopDense,
    TopSparseWithSun,
}

fn pattern_drive(pattern: Pattern, region: usize, i: usize, width: u32, height: u32) -> f64 {
    let (u, v) = uv(i, width, height);
    match pattern {
        Pattern::Base => BASE_DRIVE + 0.08 * (9.0 * u + 2.0).sin() * (7.0 * v + 1.0).sin(),
        Pattern::TopDense => TOP_DENSE_DRIVE + 0.15 * (6.0 * u + 0.3).cos() * (10.0 * v + 2.5).sin(),
        Pattern::TopSparseWithSun if region == SUN_REGION => f64::from(u8::from(in_sun(i, width, height))),
        Pattern::TopSparseWithSun => TOP_PATCH_DRIVE + 0.06 * (13.0 * u + 0.5).sin() * (11.0 * v + 2.0).sin(),
    }
}

/// Inside the sun: a disc at the middle of `SUN_REGION`.
fn in_sun(i: usize, width: u32, height: u32) -> bool {
    let (x, y) = ((i % width as usize) as f64, (i / width as usize) as f64);
    let centre_x = (SUN_REGION as f64 + 0.5) * f64::from(width) / f64::from(REGION_COLUMNS);
    let centre_y = 0.5 * f64::from(height);
    (x - centre_x).hypot(y - centre_y) <= SUN_RADIUS_PX
}

/// The rendered components, at the object pixels only, in the green channel's
/// radiance (relative units).
pub struct Components {
    pub region_count: usize,
    /// Row-major camera indices of the object pixels the figures pool over.
    pub pixels: Vec<usize>,
    /// `[region][pixel]` for each pattern.
    pub base: Vec<Vec<f64>>,
    pub top_dense: Vec<Vec<f64>>,
    pub top_sparse_with_sun: Vec<Vec<f64>>,
    pub black: Vec<f64>,
    pub render_secs: f64,
}

/// The drive frame that lights only the projector pixels where `drive` is non-zero.
fn drive_frame(width: u32, height: u32, drive: impl Fn(usize) -> f64) -> DriveFrame {
    DriveFrame::Image { width_px: width, height_px: height, drive_rgb: (0..(width * height) as usize).map(|i| [drive(i); 3]).collect() }
}

/// `L_s` of a drive frame less the black projector's: the light the pattern adds.
fn added_light(rig: &PreparedRig, frame: &DriveFrame, black: &ScreenRadiance) -> Result<ScreenRadiance, String> {
    let lit = rig.screen_radiance(frame).map_err(|e| e.to_string())?;
    // G M g(v) ≥ 0; only rounding can take the difference below zero.
    let added = lit.radiance_rel.iter().zip(&black.radiance_rel).map(|(l, b)| [0, 1, 2].map(|c| (l[c] - b[c]).max(0.0))).collect();
    rig.intended_radiance(added).map_err(|e| e.to_string())
}

/// Renders every component once at the pose `world_from_board`.
pub fn render_components(rig: &PreparedRig, world_from_board: &Isometry3<f64>, options: &RigRenderOptions) -> Result<Components, String> {
    let start = std::time::Instant::now();
    let (width, height) = (rig.footprints().width_px, rig.footprints().height_px);
    let grid = RegionGrid { columns: REGION_COLUMNS, rows: 1 };
    let region_of = |i: usize| grid.region_of((i % width as usize) as u32, (i / width as usize) as u32, width, height) as usize;
    let cache = rig.prepare_pose(0, world_from_board, options).map_err(|e| e.to_string())?;
    let black_screen = rig.screen_radiance(&DriveFrame::Uniform([0.0; 3])).map_err(|e| e.to_string())?;
    let black_image = cache.render_frame(&black_screen).map_err(|e| e.to_string())?;
    let pixels: Vec<usize> = black_image.object_mask.iter().enumerate().filter_map(|(i, on)| on.then_some(i)).collect();
    // The coarse transport cut's first-order terms can dip a dark pixel a little below
    // zero; light is not negative, and frames are sums of these very images, so
    // clamping keeps the twin's frames and the prediction's samples identical.
    let green = |image: &vilcap_twin::rig::RigImage| -> Vec<f64> { pixels.iter().map(|&i| image.radiance_rel[i][CHANNEL].max(0.0)).collect() };
    let black = green(&black_image);
    let region_count = REGION_COLUMNS as usize;
    let render = |pattern: Pattern| -> Result<Vec<Vec<f64>>, String> {
        (0..region_count)
            .map(|region| {
                let frame = drive_frame(width, height, |i| if region_of(i) == region { pattern_drive(pattern, region, i, width, height) } else { 0.0 });
                let image = cache.render_frame(&added_light(rig, &frame, &black_screen)?).map_err(|e| e.to_string())?;
                Ok(green(&image))
            })
            .collect()
    };
    Ok(Components {
        region_count,
        base: render(Pattern::Base)?,
        top_dense: render(Pattern::TopDense)?,
        top_sparse_with_sun: render(Pattern::TopSparseWithSun)?,
        pixels,
        black,
        render_secs: start.elapsed().as_secs_f64(),
    })
}
