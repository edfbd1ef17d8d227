//! The documents of a run's journal (JSON lines, append-only), after Bluesky's
//! start / descriptor / event / stop, with our own checkpoint, choice and interruption
//! documents. Large data (frames) are referenced from events by path, never inlined.
//!
//! Determinism contract: everything under `data` (and every other field not named
//! `timestamps` or `wall_utc`) is the same in a resumed run as in an uninterrupted one.
//! Timestamps, device counters, interruption documents and each session's latency
//! measurement are not.

use crate::plan::{Plan, View};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use vilcap_api::{ClockTime, DeviceInfo, PanTiltPosition};
use vilcap_scene::ContentHash;

pub const JOURNAL_FORMAT_VERSION: u32 = 1;

// A journal line is read or written one at a time; boxing the start document would buy
// nothing but an indirection in every match.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "doc", rename_all = "kebab-case")]
pub enum Document {
    Start(StartDoc),
    Descriptor(DescriptorDoc),
    Choice(ChoiceDoc),
    Event(EventDoc),
    Checkpoint(CheckpointDoc),
    Interruption(InterruptionDoc),
    /// The projector latency a session measured at bring-up (one per session).
    Latency(LatencyDoc),
    Stop(StopDoc),
}

impl Document {
    /// Documents that close a unit of work: the journal is consistent after each.
    /// A pose's events are only committed by the checkpoint that follows them.
    pub fn is_commit_boundary(&self) -> bool {
        !matches!(self, Document::Event(_))
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub software_version: String,
    pub git_hash: String,
    pub rig_sha256: ContentHash,
    pub calibration_sha256: ContentHash,
    pub devices: Vec<DeviceInfo>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartDoc {
    pub format_version: u32,
    pub run_id: String,
    pub run_name: String,
    pub dry_run: bool,
    pub planned_poses: usize,
    pub planned_steps: usize,
    pub planned_frames: usize,
    pub provenance: Provenance,
    pub plan: Plan,
    pub wall_utc: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldDescriptor {
    pub name: String,
    /// `number`, `integer`, `string`, `array`, `file`.
    pub dtype: String,
    /// Units of the value (`secs`, `rad`, `counts`, `counts_per_sec`, or `none`).
    pub units: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DescriptorDoc {
    pub stream: String,
    pub fields: Vec<FieldDescriptor>,
}

/// The view chosen for a pose of an adaptive segment, journaled before the pose runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChoiceDoc {
    pub pose_index: usize,
    pub candidate_index: usize,
    pub view: View,
    pub planned_start: ClockTime,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventDoc {
    pub stream: String,
    /// Global, gap-free, starting at 1; a re-captured pose keeps its numbers.
    pub seq_num: u64,
    pub pose_index: usize,
    pub data: EventData,
    pub timestamps: EventTimestamps,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum EventData {
    /// One grabbed camera frame.
    Frame {
        camera: String,
        pattern: usize,
        frame_code: u64,
        exposure_secs: f64,
        gain_db: f64,
        bit_depth: u32,
        pedestal_counts: f64,
        /// On the run's clock (virtual in a dry run).
        exposure_start: ClockTime,
        pan_rad: f64,
        tilt_rad: f64,
        /// Relative to the run folder, when raw frames are kept.
        file: Option<String>,
        samples_sha256: String,
        /// Saturated samples of the scene (the witness card left out).
        saturated_pixels: u64,
        /// The weight this frame entered the pose's `H` with: the pattern's, or for a
        /// black frame scaled where probe levels were not captured (`skipped_patterns`).
        /// Journals before it have the pattern's weight (absent: `None`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<f64>,
    },
    /// A grabbed frame not used: its frame code was not its pattern's (late, another
    /// code, or too weak to read), or it saturated (grabbed again at a shorter
    /// exposure). Journaled, never averaged in.
    RejectedFrame {
        camera: String,
        pattern: usize,
        frame_code: u64,
        /// The low bits the projector showed, and what the frame read.
        expected_code: u32,
        seen_code: u32,
        min_contrast: f64,
        /// `late`, `other`, `unclear` or `saturated`.
        verdict: String,
        exposure_start: ClockTime,
        /// Relative to the run folder, when raw frames are kept.
        file: Option<String>,
        samples_sha256: String,
        exposure_secs: f64,
    },
    /// The pose's result `H` for one camera: written always.
    PoseResult {
        camera: String,
        file: String,
        width: u32,
        height: u32,
        valid_pixels: u64,
        /// Mean of `H` over valid pixels (counts per second), a quick health figure.
        mean_value: f64,
        /// The witness card's cells in the pose's shortest-exposure frame (counts per
        /// second; `None` for a dark or clipped cell): the lamp's brightness now
        /// (engine/lamp.rs). Empty where there is no card.
        card_cell_rates_counts_per_sec: Vec<Option<f64>>,
        /// `H` was divided by this: the lamp's brightness relative to the run's first
        /// pose with a card (1 for that pose; `None`: not corrected).
        lamp_factor: Option<f64>,
        pixels_sha256: String,
        /// Patterns not captured at this pose: probe levels with nothing to show at its
        /// view (engine/session/pose_patterns.rs). Absent in older journals: none.
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        skipped_patterns: Vec<usize>,
        /// A multiplexed plan's design at this pose: what each frame slot showed.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        multiplex: Option<PoseDesignDoc>,
    },
}

/// The design a multiplexed pose was captured with (engine/session/pose_design.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseDesignDoc {
    /// The design kind (`all_regions`, `seed_s_matrix`, `one_at_a_time`,
    /// `unsaturated_groups`, `c_optimal`) and its full name.
    pub kind: String,
    pub name: String,
    /// Whether the chooser took it (`false`: the plan named it).
    pub chosen: bool,
    /// Predicted pooled `var(H)` at the reference samples, (e/s)².
    pub predicted_var_h_e2_per_s2: f64,
    /// Per frame slot: the level each region showed (`None`: dark).
    pub levels_of_frames: Vec<Vec<Option<i32>>>,
    /// Per frame slot: its exposure and its weight in `H`.
    pub exposures_secs: Vec<f64>,
    pub weights: Vec<f64>,
    /// Every candidate ranked, lowest predicted `var(H)` first: (`kind: name`, its
    /// prediction; `None` where it could not make `H` here).
    pub ranking: Vec<(String, Option<f64>)>,
}

/// What differs between an interrupted and an uninterrupted run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventTimestamps {
    pub wall_utc: String,
    /// The camera's own frame counter and clock, where the event is a frame.
    pub device_sequence_number: Option<u64>,
    pub device_timestamp_secs: Option<f64>,
    /// Clock time when the event was produced (virtual in a dry run).
    pub clock: ClockTime,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckpointDoc {
    pub pose_index: usize,
    pub view: View,
    /// The next free event sequence number after this pose.
    pub next_seq_num: u64,
    /// Planned clock time at the end of the pose.
    pub planned_end: ClockTime,
    pub pan_tilt: PanTiltPosition,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InterruptionKind {
    SessionStart,
    Pause,
    Resume,
    Suspend,
    Unsuspend,
    Stop,
    Abort,
    Halt,
    Recovered,
}

/// The projector's latency as a session measured it (engine/latency.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencyDoc {
    pub camera: String,
    pub exposure_secs: f64,
    /// Per trial: submit → the first exposure that saw the frame code in full.
    pub trials_secs: Vec<f64>,
    pub max_secs: f64,
    /// What the plan allows each show (the rig's `latency_frames` / `refresh_hz`).
    pub planned_secs: f64,
    pub wall_utc: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InterruptionDoc {
    pub what: InterruptionKind,
    pub reason: String,
    /// The pose being worked on (its partial work is discarded and redone on resume).
    pub pose_index: Option<usize>,
    pub wall_utc: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExitStatus {
    Done,
    Stopped,
    Halted,
    Paused,
    Failed,
    Broken,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StopDoc {
    pub exit_status: ExitStatus,
    pub reason: String,
    pub poses_done: usize,
    /// Events per stream, so a reader can tell it got everything.
    pub events_per_stream: BTreeMap<String, u64>,
    pub wall_utc: String,
}
