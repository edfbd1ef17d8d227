//! The sequence file as written: serde structs only, degrees as in the file. Every
//! table denies unknown keys, so a typo or a unit-less key (`exposure`) is an error,
//! never a silently ignored setting.

use serde::Deserialize;

/// The one sequence format this build reads.
pub const SEQUENCE_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SequenceFile {
    pub format_version: u32,
    pub name: String,
    /// Rig name: `<calibration_root>/<rig>/rig.toml`.
    pub rig: String,
    /// Pins: refuse the plan if the loaded rig or its calibration hash otherwise.
    #[serde(default)]
    pub rig_sha256: Option<String>,
    #[serde(default)]
    pub calibration_sha256: Option<String>,
    pub seed: u64,
    /// Absent: keep for a real capture, drop for a dry run.
    #[serde(default)]
    pub keep_raw_frames: Option<bool>,
    pub settle_secs: f64,
    pub speed_deg_per_sec: f64,
    pub accel_deg_per_sec2: f64,
    #[serde(default = "default_grab_timeout_secs")]
    pub grab_timeout_secs: f64,
    /// Absent: every rig camera, in rig order.
    #[serde(default)]
    pub cameras: Option<Vec<String>>,
    /// Absent rather than required so that "no patterns" is an empty-plan fault, not
    /// a missing key: the person wrote a sequence that captures nothing.
    #[serde(default)]
    pub patterns: Vec<PatternEntry>,
    #[serde(default)]
    pub segments: Vec<SegmentEntry>,
    /// The light probe the `probe_level` patterns show.
    #[serde(default)]
    pub probe: Option<ProbeEntry>,
    #[serde(default)]
    pub multiplex: Option<MultiplexEntry>,
}

/// `[multiplex]`: the probe's frames multiplexed over a grid of projector regions, the
/// design chosen per pose (or named).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MultiplexEntry {
    /// `[columns, rows]` of the region grid on the projector image.
    pub regions: [u32; 2],
    /// Frames per pose and camera, black frames included.
    pub frames: usize,
    #[serde(default)]
    pub min_black_frames: Option<usize>,
    /// The longest exposure; a frame predicted to saturate is given a shorter one.
    pub exposure_secs: f64,
    #[serde(default)]
    pub gain_db: f64,
    /// `chosen` (default), or one design: `all-regions`, `seed-s-matrix`,
    /// `one-at-a-time`, `unsaturated-groups`, `c-optimal`.
    #[serde(default)]
    pub design: Option<String>,
    /// The albedo of the Lambertian reference point the prediction sees (default 0.5).
    #[serde(default)]
    pub reference_albedo: Option<f64>,
}

/// `[probe]`: the light probe a capture is lit by, and its exposure levels.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeEntry {
    /// `sky` (the built-in procedural sky) or a file beside the sequence
    /// (`.exr`, `.hdr`, `.pfm`; lat-long, angular or cube cross, told by its shape).
    pub source: String,
    /// Yaw, pitch, roll of the probe against the board, degrees.
    #[serde(default)]
    pub rotation_deg: Option<[f64; 3]>,
    /// A factor on every probe value (a probe's absolute scale is arbitrary).
    #[serde(default)]
    pub scale: Option<f64>,
    /// Lowest and highest exposure level `L` (level `L` stands for 10^L).
    pub levels: [i32; 2],
    /// The lat-long width the probe is resampled to (default 1024).
    #[serde(default)]
    pub latlong_width_px: Option<usize>,
    /// The point on the board the probe is composed for (the object's centre), metres
    /// in the board frame. Absent: the twin's object centre in a dry run, the board's
    /// origin in a capture.
    #[serde(default)]
    pub object_point_board_m: Option<[f64; 3]>,
}

fn default_grab_timeout_secs() -> f64 {
    5.0
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatternEntry {
    pub name: String,
    /// The whole frame's drive, or a scale on `image_file` (default [1, 1, 1] then).
    #[serde(default)]
    pub drive: Option<[f64; 3]>,
    #[serde(default)]
    pub image_file: Option<String>,
    pub exposure_secs: f64,
    #[serde(default)]
    pub gain_db: f64,
    pub weight: f64,
    /// Show the `[probe]` at this level at each pose (composed per pose), instead of
    /// `drive`/`image_file`.
    #[serde(default)]
    pub probe_level: Option<i32>,
}

/// One `[[segments]]` table, flat: an internally tagged enum would make serde buffer
/// the table and lose every key's line and column, so the per-kind keys are optional
/// here and [`SegmentEntry::typed`] checks which belong to which kind.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentEntry {
    pub kind: SegmentKind,
    #[serde(default)]
    pub pan_start_deg: Option<f64>,
    #[serde(default)]
    pub pan_stop_deg: Option<f64>,
    #[serde(default)]
    pub pan_step_deg: Option<f64>,
    #[serde(default)]
    pub tilt_deg: Option<Vec<f64>>,
    #[serde(default)]
    pub views_deg: Option<Vec<[f64; 2]>>,
    /// `directions` segments: [azimuth, elevation] in the board frame, degrees.
    #[serde(default)]
    pub directions_deg: Option<Vec<[f64; 2]>>,
    #[serde(default)]
    pub count: Option<usize>,
    #[serde(default)]
    pub chooser: Option<ChooserEntry>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SegmentKind {
    Grid,
    Views,
    /// Board-frame view directions, planned into poses (directions.rs).
    Directions,
    Adaptive,
}

impl SegmentKind {
    pub fn name(self) -> &'static str {
        match self {
            SegmentKind::Grid => "grid",
            SegmentKind::Views => "views",
            SegmentKind::Directions => "directions",
            SegmentKind::Adaptive => "adaptive",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChooserEntry {
    FarthestFirst,
    SlfQuality,
}

/// A segment once its kind's keys are known to be there, still in degrees.
#[derive(Debug, Clone, PartialEq)]
pub enum SegmentSpec {
    Grid { pan_start_deg: f64, pan_stop_deg: f64, pan_step_deg: f64, tilt_deg: Vec<f64> },
    Views { views_deg: Vec<[f64; 2]> },
    Directions { directions_deg: Vec<[f64; 2]> },
    Adaptive { count: usize, chooser: ChooserEntry, views_deg: Vec<[f64; 2]> },
}
