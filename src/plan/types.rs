//! A plan: the explicit, validated list of steps a sequence compiles to. Plans are
//! data: `vilcap plan` prints, counts, times and sizes them without touching hardware,
//! and the engine executes exactly these steps.

use serde::{Deserialize, Serialize};
use vilcap_api::ClockTime;
use vilcap_scene::ContentHash;

pub const PLAN_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub format_version: u32,
    pub sequence_name: String,
    /// Where the sequence came from (a path, or `embedded:<name>`).
    pub sequence_source: String,
    pub sequence_sha256: ContentHash,
    pub rig_name: String,
    pub rig_sha256: ContentHash,
    pub calibration_sha256: ContentHash,
    /// Every noise seed of a dry run derives from this and the step, never from a stream.
    pub seed: u64,
    /// Keep every raw frame losslessly (default for real captures, off for dry runs).
    pub keep_raw_frames: bool,
    /// Patterns the `ShowPattern` steps refer to by index.
    pub patterns: Vec<Pattern>,
    /// How each pose is captured once its view is known.
    pub template: PoseTemplate,
    pub segments: Vec<Segment>,
    pub totals: PlanTotals,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<PlanProbe>,
    /// The probe's frames multiplexed over regions (`[multiplex]`), where asked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multiplex: Option<PlanMultiplex>,
    /// What became of each direction of the `directions` segments (directions.rs).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub directions: Vec<super::directions::DirectionOutcome>,
}

/// A view: where the pan/tilt puts the object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct View {
    pub pan_rad: f64,
    pub tilt_rad: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pattern {
    pub name: String,
    /// Drive value per projector primary, in [0, 1]: the whole frame, or a scale on
    /// `image_file` where one is given.
    pub drive_rgb: [f32; 3],
    /// A PNG whose pixels (normalised to [0, 1]) are shown, scaled by `drive_rgb`.
    /// Stored as given and resolved against the sequence's folder.
    pub image_file: Option<String>,
    pub exposure_secs: f64,
    pub gain_db: f64,
    /// Weight of this pattern's frames in the pose's result `H = Σ w_j a_j`.
    pub weight: f64,
    /// The plan's probe composed at this level for each pose (drive is then 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe_level: Option<i32>,
    /// Frame `k` of the pose's multiplexing design (`Plan::multiplex`): what it shows,
    /// its exposure (at most `exposure_secs`) and weight are decided per pose.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multiplex_frame: Option<usize>,
}

/// `[multiplex]`, checked: the probe's frames over a grid of projector regions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanMultiplex {
    pub columns: u32,
    pub rows: u32,
    /// Frames per pose and camera, black frames included.
    pub frames: usize,
    pub min_black_frames: usize,
    pub exposure_secs: f64,
    pub gain_db: f64,
    /// `None`: chosen per pose by predicted `var(H)`; else that design's kind slug.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<String>,
    pub reference_albedo: f64,
}

impl PlanMultiplex {
    pub fn region_count(&self) -> usize {
        (self.columns * self.rows) as usize
    }
}

/// The light probe of a plan with probe patterns, resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanProbe {
    /// `sky`, or the file's absolute path.
    pub source: String,
    pub rotation_deg: [f64; 3],
    pub scale: f64,
    pub level_min: i32,
    pub level_max: i32,
    pub latlong_width_px: usize,
    /// `[probe].object_point_board_m`, as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object_point_board_m: Option<[f64; 3]>,
}

/// The per-pose program, the same for every view: settle, then per camera and pattern
/// show → expose → grab, then checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseTemplate {
    pub cameras: Vec<String>,
    pub settle_secs: f64,
    pub speed_rad_per_sec: f64,
    pub accel_rad_per_sec2: f64,
    /// Each pose is approached from (pan − this, tilt − this), so backlash is always
    /// taken up from the same side.
    pub backlash_approach_rad: f64,
    /// Real-time safety bound on one grab (not part of the schedule).
    pub grab_timeout_secs: f64,
    /// Projector refresh period and latency, for the schedule.
    pub projector_latency_secs: f64,
    /// Readout per camera, for the schedule, in `cameras` order.
    pub readout_secs: Vec<f64>,
    /// The projector's warm-up before the first pose (the rig's `warmup_secs`).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub warmup_secs: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Segment {
    /// Poses known at plan time.
    Fixed { poses: Vec<PlannedPose> },
    /// `count` poses whose views are chosen at run time from `candidates`; each choice
    /// is journaled, so a resume replays it.
    Adaptive { count: usize, candidates: Vec<View>, chooser: ChooserKind },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChooserKind {
    /// The candidate farthest (in angle) from every view captured so far; ties go to
    /// the lower index. Deterministic, so a dry run is reproducible.
    FarthestFirst,
    /// The candidate whose camera would see the most of the SLF's quality heuristic ψ
    /// (undersampled and still surprising surface, `vilcap_slf::surface::QualityTracker`);
    /// farthest-first where the run builds no SLF. Deterministic too.
    SlfQuality,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannedPose {
    /// Global pose index across all segments.
    pub index: usize,
    pub view: View,
    /// Planned clock time at which the final move (from the approach point) begins.
    /// The engine sets a virtual clock to it, so simulated state is a function of it.
    pub start: ClockTime,
    pub steps: Vec<Step>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MovePurpose {
    /// To the approach point; its duration depends on where the unit was.
    Approach,
    /// From the approach point to the pose; always the same.
    Final,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "step", rename_all = "kebab-case")]
pub enum Step {
    Move { pan_rad: f64, tilt_rad: f64, speed_rad_per_sec: f64, accel_rad_per_sec2: f64, purpose: MovePurpose },
    Settle { secs: f64 },
    ShowPattern { pattern: usize, frame_code: u64 },
    Expose { camera: String, exposure_secs: f64, gain_db: f64 },
    Grab { camera: String, pattern: usize },
    Checkpoint,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanTotals {
    pub poses: usize,
    pub steps: usize,
    pub moves: usize,
    pub frames: usize,
    /// Planned schedule from the first step to the last checkpoint.
    pub eta_secs: f64,
    /// Bytes the run folder will need (frames kept, pose results, journal).
    pub disk_bytes: u64,
}
