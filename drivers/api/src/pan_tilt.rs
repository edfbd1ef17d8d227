//! Pan/tilt units: two rotary axes, radians inside.

use crate::error::{DeviceError, DeviceResult};
use crate::lifecycle::Lifecycle;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PanTiltPosition {
    pub pan_rad: f64,
    pub tilt_rad: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisLimits {
    pub min_rad: f64,
    pub max_rad: f64,
}

impl AxisLimits {
    pub fn contains(&self, angle_rad: f64) -> bool {
        angle_rad >= self.min_rad && angle_rad <= self.max_rad
    }
    /// Whether `inner` lies within these limits.
    pub fn encloses(&self, inner: &AxisLimits) -> bool {
        inner.min_rad >= self.min_rad && inner.max_rad <= self.max_rad
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PanTiltLimits {
    pub pan: AxisLimits,
    pub tilt: AxisLimits,
    pub max_speed_rad_per_sec: f64,
    pub max_accel_rad_per_sec2: f64,
}

impl PanTiltLimits {
    /// Refuse a move outside these limits, naming the quantity (degrees at the interface).
    pub fn check(&self, device: &str, cmd: &MoveCommand) -> DeviceResult<()> {
        let limit = |quantity: &str, requested: f64, min: f64, max: f64| DeviceError::Limit {
            device: device.to_string(),
            quantity: quantity.to_string(),
            requested,
            min,
            max,
        };
        if !self.pan.contains(cmd.pan_rad) {
            return Err(limit("pan_deg", cmd.pan_rad.to_degrees(), self.pan.min_rad.to_degrees(), self.pan.max_rad.to_degrees()));
        }
        if !self.tilt.contains(cmd.tilt_rad) {
            return Err(limit("tilt_deg", cmd.tilt_rad.to_degrees(), self.tilt.min_rad.to_degrees(), self.tilt.max_rad.to_degrees()));
        }
        if !(cmd.speed_rad_per_sec > 0.0 && cmd.speed_rad_per_sec <= self.max_speed_rad_per_sec) {
            return Err(limit("speed_deg_per_sec", cmd.speed_rad_per_sec.to_degrees(), 0.0, self.max_speed_rad_per_sec.to_degrees()));
        }
        if !(cmd.accel_rad_per_sec2 > 0.0 && cmd.accel_rad_per_sec2 <= self.max_accel_rad_per_sec2) {
            return Err(limit("accel_deg_per_sec2", cmd.accel_rad_per_sec2.to_degrees(), 0.0, self.max_accel_rad_per_sec2.to_degrees()));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MoveCommand {
    pub pan_rad: f64,
    pub tilt_rad: f64,
    pub speed_rad_per_sec: f64,
    pub accel_rad_per_sec2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum MotionStatus {
    /// At rest at the last goal.
    Idle,
    /// Moving; `progress` in [0, 1] of the current move.
    Moving { progress: f64 },
    /// Stopped by a halt before reaching the goal.
    Halted,
    /// The unit reports a fault (stall, overload, limit switch).
    Fault { message: String },
}

/// What may be read from a pan/tilt in any state after configuration.
pub trait PanTiltRead {
    fn position(&self) -> DeviceResult<PanTiltPosition>;
    fn motion_status(&self) -> DeviceResult<MotionStatus>;
    /// The unit's hard limits, as read from the unit.
    fn hard_limits(&self) -> PanTiltLimits;
    /// The soft limits in force (inside the hard ones).
    fn soft_limits(&self) -> PanTiltLimits;
    fn torque_enabled(&self) -> DeviceResult<bool>;
}

/// Commands; reachable only through an [`crate::Active`] device.
pub trait PanTilt: PanTiltRead + Lifecycle {
    /// Start a move; returns at once. Refused outside the soft limits.
    fn start_move(&mut self, cmd: &MoveCommand) -> DeviceResult<()>;
    /// Stop now, where the axes are.
    fn halt(&mut self) -> DeviceResult<()>;
    /// Go to the zero position (not a recalibration sweep).
    fn home(&mut self, speed_rad_per_sec: f64, accel_rad_per_sec2: f64) -> DeviceResult<()>;
    /// Narrow the soft limits; refused if they leave the hard ones.
    fn set_soft_limits(&mut self, limits: PanTiltLimits) -> DeviceResult<()>;
    fn set_torque(&mut self, enabled: bool) -> DeviceResult<()>;
}

impl<T: PanTiltRead + ?Sized> PanTiltRead for Box<T> {
    fn position(&self) -> DeviceResult<PanTiltPosition> {
        (**self).position()
    }
    fn motion_status(&self) -> DeviceResult<MotionStatus> {
        (**self).motion_status()
    }
    fn hard_limits(&self) -> PanTiltLimits {
        (**self).hard_limits()
    }
    fn soft_limits(&self) -> PanTiltLimits {
        (**self).soft_limits()
    }
    fn torque_enabled(&self) -> DeviceResult<bool> {
        (**self).torque_enabled()
    }
}

impl<T: PanTilt + ?Sized> PanTilt for Box<T> {
    fn start_move(&mut self, cmd: &MoveCommand) -> DeviceResult<()> {
        (**self).start_move(cmd)
    }
    fn halt(&mut self) -> DeviceResult<()> {
        (**self).halt()
    }
    fn home(&mut self, speed_rad_per_sec: f64, accel_rad_per_sec2: f64) -> DeviceResult<()> {
        (**self).home(speed_rad_per_sec, accel_rad_per_sec2)
    }
    fn set_soft_limits(&mut self, limits: PanTiltLimits) -> DeviceResult<()> {
        (**self).set_soft_limits(limits)
    }
    fn set_torque(&mut self, enabled: bool) -> DeviceResult<()> {
        (**self).set_torque(enabled)
    }
}

/// Duration of a point-to-point move on one axis with a trapezoidal velocity profile
/// (triangular when the distance is too short to reach `speed`). The plan's timing
/// model and the simulators share this one function, so a dry run's schedule is exact.
pub fn trapezoid_duration_secs(distance_rad: f64, speed_rad_per_sec: f64, accel_rad_per_sec2: f64) -> f64 {
    let d = distance_rad.abs();
    // NaN speeds and accelerations count as no motion, like zero ones.
    let positive = |x: f64| x > 0.0;
    if d == 0.0 || !positive(speed_rad_per_sec) || !positive(accel_rad_per_sec2) {
        return 0.0;
    }
    let ramp_distance = speed_rad_per_sec * speed_rad_per_sec / accel_rad_per_sec2;
    if d >= ramp_distance {
        d / speed_rad_per_sec + speed_rad_per_sec / accel_rad_per_sec2
    } else {
        2.0 * (d / accel_rad_per_sec2).sqrt()
    }
}

/// Position along a trapezoidal profile `t` seconds into a move of `distance_rad`
/// (signed), for the same parameters as [`trapezoid_duration_secs`].
pub fn trapezoid_position_rad(distance_rad: f64, speed_rad_per_sec: f64, accel_rad_per_sec2: f64, t: f64) -> f64 {
    let total = trapezoid_duration_secs(distance_rad, speed_rad_per_sec, accel_rad_per_sec2);
    if t <= 0.0 || total == 0.0 {
        return 0.0;
    }
    if t >= total {
        return distance_rad;
    }
    let d = distance_rad.abs();
    let a = accel_rad_per_sec2;
    let v_peak = speed_rad_per_sec.min((d * a).sqrt());
    let t_ramp = v_peak / a;
    let s = if t < t_ramp {
        0.5 * a * t * t
    } else if t < total - t_ramp {
        0.5 * a * t_ramp * t_ramp + v_peak * (t - t_ramp)
    } else {
        let tr = total - t;
        d - 0.5 * a * tr * tr
    };
    s.min(d) * distance_rad.signum()
}

/// Duration of a two-axis move: both axes start together, the slower one decides.
pub fn move_duration_secs(from: PanTiltPosition, cmd: &MoveCommand) -> f64 {
    let pan = trapezoid_duration_secs(cmd.pan_rad - from.pan_rad, cmd.speed_rad_per_sec, cmd.accel_rad_per_sec2);
    let tilt = trapezoid_duration_secs(cmd.tilt_rad - from.tilt_rad, cmd.speed_rad_per_sec, cmd.accel_rad_per_sec2);
    pan.max(tilt)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_its_goal_exactly_at_its_duration() {
        for (d, v, a) in [(1.0, 0.5, 1.0), (0.01, 0.5, 1.0), (-0.7, 0.3, 0.2)] {
            let t = trapezoid_duration_secs(d, v, a);
            assert!((trapezoid_position_rad(d, v, a, t) - d).abs() < 1e-12);
            assert!((trapezoid_position_rad(d, v, a, t * 0.5) - d * 0.5).abs() < 1e-9, "symmetric profile");
            assert_eq!(trapezoid_position_rad(d, v, a, 0.0), 0.0);
        }
        // 1 rad at 0.5 rad/s with 1 rad/s²: 0.25 rad in each ramp (0.5 s), 0.5 rad cruise (1 s).
        assert!((trapezoid_duration_secs(1.0, 0.5, 1.0) - 2.5).abs() < 1e-12);
    }
}
