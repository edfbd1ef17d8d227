//! Hand-built documents for the records tests (compiled only under `cfg(test)`).

use super::documents::*;
use crate::plan::View;
use std::collections::BTreeMap;
use vilcap_api::{ClockTime, PanTiltPosition};

pub fn timestamps(wall_utc: &str) -> EventTimestamps {
    EventTimestamps {
        wall_utc: wall_utc.to_string(),
        device_sequence_number: Some(7),
        device_timestamp_secs: Some(1.5),
        clock: ClockTime { nanos: 1_000 },
    }
}

pub fn frame_event(seq_num: u64, pose_index: usize, file: Option<&str>) -> Document {
    Document::Event(EventDoc {
        stream: "primary".to_string(),
        seq_num,
        pose_index,
        data: EventData::Frame {
            camera: "cam0".to_string(),
            pattern: 1,
            frame_code: 42,
            exposure_secs: 0.01,
            gain_db: 0.0,
            bit_depth: 12,
            pedestal_counts: 64.0,
            exposure_start: ClockTime { nanos: 500 },
            pan_rad: 0.1,
            tilt_rad: -0.2,
            file: file.map(str::to_string),
            samples_sha256: "00".repeat(32),
            saturated_pixels: 0,
            weight: Some(1.0),
        },
        timestamps: timestamps("2026-01-01T00:00:00.000Z"),
    })
}

pub fn pose_result_event(seq_num: u64, pose_index: usize, file: &str) -> Document {
    Document::Event(EventDoc {
        stream: "pose-result".to_string(),
        seq_num,
        pose_index,
        data: EventData::PoseResult {
            camera: "cam0".to_string(),
            file: file.to_string(),
            width: 2,
            height: 2,
            valid_pixels: 4,
            mean_value: 1.0,
            card_cell_rates_counts_per_sec: Vec::new(),
            lamp_factor: None,
            pixels_sha256: "11".repeat(32),
            skipped_patterns: Vec::new(),
            multiplex: None,
        },
        timestamps: timestamps("2026-01-01T00:00:01.000Z"),
    })
}

pub fn checkpoint(pose_index: usize, next_seq_num: u64) -> Document {
    Document::Checkpoint(CheckpointDoc {
        pose_index,
        view: View {
            pan_rad: 0.1,
            tilt_rad: -0.2,
        },
        next_seq_num,
        planned_end: ClockTime { nanos: 2_000 },
        pan_tilt: PanTiltPosition {
            pan_rad: 0.1,
            tilt_rad: -0.2,
        },
    })
}

pub fn interruption(what: InterruptionKind) -> Document {
    Document::Interruption(InterruptionDoc {
        what,
        reason: "test".to_string(),
        pose_index: Some(1),
        wall_utc: "2026-01-01T00:00:02.000Z".to_string(),
    })
}

pub fn stop(exit_status: ExitStatus, poses_done: usize, wall_utc: &str) -> Document {
    let mut events_per_stream = BTreeMap::new();
    events_per_stream.insert("primary".to_string(), poses_done as u64);
    Document::Stop(StopDoc {
        exit_status,
        reason: "test".to_string(),
        poses_done,
        events_per_stream,
        wall_utc: wall_utc.to_string(),
    })
}
