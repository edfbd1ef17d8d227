//! One pose's steps and their planned durations. The compiler (for fixed poses) and
//! the engine (for adaptive poses, at run time) both expand poses here, and the pose
//! timings are sums over exactly these steps, so the schedule cannot drift from them.

use super::types::{MovePurpose, Pattern, PlannedPose, PoseTemplate, Step, View};
use vilcap_api::{move_duration_secs, ClockTime, MoveCommand, PanTiltPosition};

/// Where each pose is approached from: below it by the backlash in both axes.
pub fn approach_point(template: &PoseTemplate, view: View) -> View {
    View { pan_rad: view.pan_rad - template.backlash_approach_rad, tilt_rad: view.tilt_rad - template.backlash_approach_rad }
}

/// Expand one pose from the plan's template; `start` is when its final move begins.
pub fn expand_pose(plan_template: &PoseTemplate, patterns: &[Pattern], index: usize, view: View, start: ClockTime) -> PlannedPose {
    let t = plan_template;
    let approach = approach_point(t, view);
    let mv = |at: View, purpose| Step::Move {
        pan_rad: at.pan_rad,
        tilt_rad: at.tilt_rad,
        speed_rad_per_sec: t.speed_rad_per_sec,
        accel_rad_per_sec2: t.accel_rad_per_sec2,
        purpose,
    };
    let mut steps = Vec::with_capacity(steps_per_pose(t, patterns));
    steps.push(mv(approach, MovePurpose::Approach));
    steps.push(mv(view, MovePurpose::Final));
    steps.push(Step::Settle { secs: t.settle_secs });
    let shows_per_pose = (t.cameras.len() * patterns.len()) as u64;
    let mut shown = 0u64;
    for camera in &t.cameras {
        for (p, pattern) in patterns.iter().enumerate() {
            steps.push(Step::ShowPattern { pattern: p, frame_code: frame_code(index, shown, shows_per_pose) });
            shown += 1;
            steps.push(Step::Expose { camera: camera.clone(), exposure_secs: pattern.exposure_secs, gain_db: pattern.gain_db });
            steps.push(Step::Grab { camera: camera.clone(), pattern: p });
        }
    }
    steps.push(Step::Checkpoint);
    PlannedPose { index, view, start, steps }
}

/// The code a pattern frame carries so a grabbed frame can be matched to its step: the
/// plan's running count of shows (every pose shows `shows_per_pose` patterns; `k` is the
/// pose's k-th). Consecutive shows, across poses too, differ by one, so the low bits the
/// projector shows (vilcap-api `frame_code`) always tell a frame from the one before it,
/// and a resumed pose shows the same codes as the uninterrupted one.
pub fn frame_code(pose_index: usize, k: u64, shows_per_pose: u64) -> u64 {
    pose_index as u64 * shows_per_pose + k
}

pub fn steps_per_pose(template: &PoseTemplate, patterns: &[Pattern]) -> usize {
    2 + 1 + 3 * template.cameras.len() * patterns.len() + 1
}

/// Planned duration of one step, given where the unit is before it.
pub fn step_secs(template: &PoseTemplate, patterns: &[Pattern], at: View, step: &Step) -> f64 {
    match step {
        Step::Move { pan_rad, tilt_rad, speed_rad_per_sec, accel_rad_per_sec2, .. } => move_duration_secs(
            PanTiltPosition { pan_rad: at.pan_rad, tilt_rad: at.tilt_rad },
            &MoveCommand { pan_rad: *pan_rad, tilt_rad: *tilt_rad, speed_rad_per_sec: *speed_rad_per_sec, accel_rad_per_sec2: *accel_rad_per_sec2 },
        ),
        Step::Settle { secs } => *secs,
        Step::ShowPattern { .. } => template.projector_latency_secs,
        Step::Expose { .. } | Step::Checkpoint => 0.0,
        Step::Grab { camera, pattern } => {
            let readout = template.cameras.iter().position(|c| c == camera).and_then(|i| template.readout_secs.get(i)).copied().unwrap_or(0.0);
            patterns.get(*pattern).map_or(0.0, |p| p.exposure_secs) + readout
        }
    }
}

/// Planned time from the start of the final move to the checkpoint (final move +
/// settle + shows + grabs).
pub fn pose_body_secs(template: &PoseTemplate, patterns: &[Pattern], view: View) -> f64 {
    let pose = expand_pose(template, patterns, 0, view, ClockTime::ZERO);
    let mut at = approach_point(template, view);
    let mut total = 0.0;
    // Step 0 is the approach; the body starts at the final move.
    for step in &pose.steps[1..] {
        total += step_secs(template, patterns, at, step);
        if let Step::Move { pan_rad, tilt_rad, .. } = step {
            at = View { pan_rad: *pan_rad, tilt_rad: *tilt_rad };
        }
    }
    total
}

/// Planned duration of the approach move from `from` (the previous view, or the park
/// position for the first pose) to `to`'s approach point.
pub fn approach_secs(template: &PoseTemplate, from: View, to: View) -> f64 {
    let pose = expand_pose(template, &[], 0, to, ClockTime::ZERO);
    step_secs(template, &[], from, &pose.steps[0])
}
