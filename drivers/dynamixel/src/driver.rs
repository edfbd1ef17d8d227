//! A pan/tilt of two X-series servos on one Protocol 2.0 bus.
//!
//! Moves are one SYNC_WRITE of Profile Acceleration, Profile Velocity and Goal
//! Position (three adjacent registers), so both axes start together; readback is one
//! SYNC_READ. Soft limits are checked before anything is sent, inside the hard limits
//! read from the servos' Min/Max Position Limit registers.

use crate::control_table as ct;
use crate::link::Link;
use crate::packet::{self, StatusPacket};
use std::sync::Mutex;
use std::time::Duration;
use vilcap_api::{
    AxisLimits, DeviceError, DeviceInfo, DeviceResult, Lifecycle, MotionStatus, MoveCommand, PanTilt, PanTiltLimits,
    PanTiltPosition, PanTiltRead, Transport,
};

#[derive(Debug, Clone, PartialEq)]
pub struct DynamixelConfig {
    /// The device's name in errors and provenance.
    pub name: String,
    pub pan_id: u8,
    pub tilt_id: u8,
    /// The servo position each axis calls 0 rad (default 2048, mid-turn).
    pub pan_zero_position: i32,
    pub tilt_zero_position: i32,
    /// Real-time bound on a reply (a servo answers within about a millisecond).
    pub reply_timeout_secs: f64,
}

impl DynamixelConfig {
    pub fn new(name: &str, pan_id: u8, tilt_id: u8) -> Self {
        DynamixelConfig {
            name: name.to_string(),
            pan_id,
            tilt_id,
            pan_zero_position: ct::DEFAULT_ZERO_POSITION,
            tilt_zero_position: ct::DEFAULT_ZERO_POSITION,
            reply_timeout_secs: 0.1,
        }
    }
}

/// What the driver remembers of the last command, for progress and for Halted.
#[derive(Debug, Clone, Copy, Default)]
struct Track {
    from: [i32; 2],
    goal: [i32; 2],
    halted: bool,
}

const NO_LIMITS: PanTiltLimits = PanTiltLimits {
    pan: AxisLimits { min_rad: 0.0, max_rad: 0.0 },
    tilt: AxisLimits { min_rad: 0.0, max_rad: 0.0 },
    max_speed_rad_per_sec: 0.0,
    max_accel_rad_per_sec2: 0.0,
};

pub struct DynamixelPanTilt {
    config: DynamixelConfig,
    /// `None` once finalized. A mutex so that read-only calls can take `&self`.
    link: Mutex<Option<Link>>,
    port_name: String,
    servos: [String; 2],
    firmware: [u8; 2],
    hard: PanTiltLimits,
    soft: PanTiltLimits,
    /// Position limits in servo steps, [pan, tilt] × (min, max).
    hard_steps: [(i32, i32); 2],
    track: Track,
}

fn le_i32(bytes: &[u8]) -> i32 {
    let mut b = [0u8; 4];
    b[..bytes.len().min(4)].copy_from_slice(&bytes[..bytes.len().min(4)]);
    i32::from_le_bytes(b)
}

impl DynamixelPanTilt {
    pub fn new(config: DynamixelConfig, transport: Box<dyn Transport>) -> Self {
        let port_name = transport.name().to_string();
        let timeout = Duration::from_secs_f64(config.reply_timeout_secs.max(0.001));
        let link = Link::new(transport, &config.name, timeout);
        DynamixelPanTilt {
            link: Mutex::new(Some(link)),
            port_name,
            servos: ["not configured".into(), "not configured".into()],
            firmware: [0, 0],
            hard: NO_LIMITS,
            soft: NO_LIMITS,
            hard_steps: [(0, 0), (0, 0)],
            track: Track::default(),
            config,
        }
    }

    fn ids(&self) -> [u8; 2] {
        [self.config.pan_id, self.config.tilt_id]
    }
    fn zeros(&self) -> [i32; 2] {
        [self.config.pan_zero_position, self.config.tilt_zero_position]
    }
    fn to_position(&self, steps: [i32; 2]) -> PanTiltPosition {
        let z = self.zeros();
        PanTiltPosition { pan_rad: ct::position_to_rad(steps[0], z[0]), tilt_rad: ct::position_to_rad(steps[1], z[1]) }
    }

    /// Run `f` on the link; refused once the link has been released.
    fn with_link<T>(&self, f: impl FnOnce(&mut Link) -> DeviceResult<T>) -> DeviceResult<T> {
        let mut guard = self.link.lock().unwrap_or_else(|p| p.into_inner());
        match guard.as_mut() {
            Some(link) => f(link),
            None => Err(DeviceError::WrongState { device: self.config.name.clone(), operation: "bus access".into(), state: "finalized".into() }),
        }
    }

    fn transact(&self, packet: &packet::Packet, ids: &[u8], params_len: usize, operation: &str) -> DeviceResult<Vec<StatusPacket>> {
        self.with_link(|link| link.transact(packet, ids, params_len, operation))
    }

    fn send(&self, packet: &packet::Packet) -> DeviceResult<()> {
        self.with_link(|link| link.send(packet))
    }

    /// One register of both servos, as [pan, tilt] statuses.
    fn sync_read(&self, address: u16, size: u16, operation: &str) -> DeviceResult<Vec<StatusPacket>> {
        let ids = self.ids();
        self.transact(&packet::sync_read(address, size, &ids), &ids, size as usize, operation)
    }

    fn read_one(&self, id: u8, address: u16, size: u16, operation: &str) -> DeviceResult<Vec<u8>> {
        let mut replies = self.transact(&packet::read(id, address, size), &[id], size as usize, operation)?;
        Ok(replies.remove(0).params)
    }

    fn write_one(&self, id: u8, reg: ct::Register, value: u32, operation: &str) -> DeviceResult<()> {
        let bytes = value.to_le_bytes()[..reg.size as usize].to_vec();
        self.transact(&packet::write(id, reg.address, &bytes), &[id], 0, operation).map(|_| ())
    }

    fn present_steps(&self) -> DeviceResult<[i32; 2]> {
        let r = self.sync_read(ct::PRESENT_POSITION.address, 4, "read present position")?;
        Ok([le_i32(&r[0].params), le_i32(&r[1].params)])
    }

    fn write_goals(&self, goal: [i32; 2]) -> DeviceResult<()> {
        let ids = self.ids();
        let data = vec![(ids[0], goal[0].to_le_bytes().to_vec()), (ids[1], goal[1].to_le_bytes().to_vec())];
        self.send(&packet::sync_write(ct::GOAL_POSITION.address, 4, &data))
    }

    /// Make the command the readback, then enable torque: a servo with torque on
    /// heads for whatever Goal Position holds, so this order means no jump.
    fn hold_then_torque_on(&mut self) -> DeviceResult<()> {
        let present = self.present_steps()?;
        self.write_goals(present)?;
        for id in self.ids() {
            self.write_one(id, ct::TORQUE_ENABLE, 1, "torque on")?;
        }
        self.track = Track { from: present, goal: present, halted: false };
        Ok(())
    }

    fn limit_error(&self, quantity: &str, requested: f64, min: f64, max: f64) -> DeviceError {
        DeviceError::Limit { device: self.config.name.clone(), quantity: quantity.into(), requested, min, max }
    }

    fn fault_message(&self, replies: &[StatusPacket]) -> DeviceResult<Option<String>> {
        let mut faults = Vec::new();
        for (axis, r) in ["pan", "tilt"].iter().zip(replies) {
            if r.error.hardware_alert {
                let status = self.read_one(r.id, ct::HARDWARE_ERROR_STATUS.address, 1, "read hardware error status")?;
                faults.push(format!("{axis} (ID {}): {}", r.id, ct::hardware_error_text(status.first().copied().unwrap_or(0))));
            }
        }
        Ok(if faults.is_empty() { None } else { Some(faults.join("; ")) })
    }
}

impl Lifecycle for DynamixelPanTilt {
    fn info(&self) -> DeviceInfo {
        let ids = self.ids();
        DeviceInfo {
            name: self.config.name.clone(),
            driver: "dynamixel".into(),
            model: format!("pan ID {}: {}; tilt ID {}: {}", ids[0], self.servos[0], ids[1], self.servos[1]),
            serial: format!("IDs {}/{} on {}", ids[0], ids[1], self.port_name),
            firmware: format!("pan {}, tilt {}", self.firmware[0], self.firmware[1]),
        }
    }

    fn on_configure(&mut self) -> DeviceResult<()> {
        let ids = self.ids();
        let zeros = self.zeros();
        let mut axes = [AxisLimits { min_rad: 0.0, max_rad: 0.0 }; 2];
        let mut max_speed = f64::INFINITY;
        for (i, &id) in ids.iter().enumerate() {
            let pong = self.transact(&packet::ping(id), &[id], 3, "ping")?.remove(0).params;
            let model = u16::from_le_bytes([pong[0], pong[1]]);
            self.servos[i] = format!("{} (model {model})", ct::model_name(model));
            self.firmware[i] = pong[2];
            let mode = self.read_one(id, ct::OPERATING_MODE.address, 1, "read operating mode")?[0];
            if mode != ct::POSITION_CONTROL_MODE {
                return Err(DeviceError::Unsupported {
                    device: self.config.name.clone(),
                    what: format!("servo ID {id} is in operating mode {mode}; this driver needs position control (3)"),
                });
            }
            // Velocity Limit (44), Max Position Limit (48), Min Position Limit (52).
            let t = self.read_one(id, ct::VELOCITY_LIMIT.address, 12, "read limits")?;
            let (velocity_limit, max, min) = (le_i32(&t[0..4]), le_i32(&t[4..8]), le_i32(&t[8..12]));
            if min >= max {
                return Err(DeviceError::MalformedReply {
                    device: self.config.name.clone(),
                    reply: format!("min {min}, max {max}"),
                    reason: format!("servo ID {id} has an empty position range"),
                });
            }
            self.hard_steps[i] = (min, max);
            axes[i] = AxisLimits { min_rad: ct::position_to_rad(min, zeros[i]), max_rad: ct::position_to_rad(max, zeros[i]) };
            // Velocity Limit 0 would mean none; then Profile Velocity's range bounds it.
            let units = if velocity_limit > 0 { velocity_limit as u32 } else { i32::MAX as u32 };
            max_speed = max_speed.min(ct::profile_velocity_to_rad_per_sec(units));
        }
        self.hard = PanTiltLimits {
            pan: axes[0],
            tilt: axes[1],
            max_speed_rad_per_sec: max_speed,
            max_accel_rad_per_sec2: ct::profile_acceleration_to_rad_per_sec2(ct::MAX_PROFILE_ACCELERATION),
        };
        self.soft = self.hard;
        Ok(())
    }

    fn on_activate(&mut self) -> DeviceResult<()> {
        self.hold_then_torque_on()
    }

    /// Holds where it is and leaves torque on: with torque off a loaded tilt axis
    /// would fall.
    fn on_deactivate(&mut self) -> DeviceResult<()> {
        self.halt()
    }

    fn on_finalize(&mut self) -> DeviceResult<()> {
        *self.link.lock().unwrap_or_else(|p| p.into_inner()) = None;
        Ok(())
    }
}

impl PanTiltRead for DynamixelPanTilt {
    fn position(&self) -> DeviceResult<PanTiltPosition> {
        Ok(self.to_position(self.present_steps()?))
    }

    fn motion_status(&self) -> DeviceResult<MotionStatus> {
        // Moving (122) through Present Position (132..136) in one read.
        let r = self.sync_read(ct::MOVING.address, 14, "read motion status")?;
        if let Some(message) = self.fault_message(&r)? {
            return Ok(MotionStatus::Fault { message });
        }
        if r.iter().any(|s| s.params[0] != 0) {
            let present = [le_i32(&r[0].params[10..14]), le_i32(&r[1].params[10..14])];
            let t = self.track;
            let progress = (0..2)
                .filter(|&i| t.goal[i] != t.from[i])
                .map(|i| (present[i] - t.from[i]) as f64 / (t.goal[i] - t.from[i]) as f64)
                .fold(f64::INFINITY, f64::min);
            let progress = if progress.is_finite() { progress.clamp(0.0, 1.0) } else { 0.0 };
            return Ok(MotionStatus::Moving { progress });
        }
        Ok(if self.track.halted { MotionStatus::Halted } else { MotionStatus::Idle })
    }

    fn hard_limits(&self) -> PanTiltLimits {
        self.hard
    }

    fn soft_limits(&self) -> PanTiltLimits {
        self.soft
    }

    fn torque_enabled(&self) -> DeviceResult<bool> {
        let r = self.sync_read(ct::TORQUE_ENABLE.address, 1, "read torque enable")?;
        Ok(r.iter().all(|s| s.params[0] != 0))
    }
}

impl PanTilt for DynamixelPanTilt {
    fn start_move(&mut self, cmd: &MoveCommand) -> DeviceResult<()> {
        self.soft.check(&self.config.name, cmd)?;
        let zeros = self.zeros();
        // Rounding to a step must not leave the hard range the soft one sits in.
        let goal = [
            ct::rad_to_position(cmd.pan_rad, zeros[0]).clamp(self.hard_steps[0].0, self.hard_steps[0].1),
            ct::rad_to_position(cmd.tilt_rad, zeros[1]).clamp(self.hard_steps[1].0, self.hard_steps[1].1),
        ];
        let from = self.present_steps()?;
        let accel = ct::rad_per_sec2_to_profile_acceleration(cmd.accel_rad_per_sec2);
        let velocity = ct::rad_per_sec_to_profile_velocity(cmd.speed_rad_per_sec);
        let ids = self.ids();
        // Profile Acceleration 108, Profile Velocity 112, Goal Position 116: adjacent.
        let data: Vec<(u8, Vec<u8>)> = (0..2)
            .map(|i| {
                let mut bytes = accel.to_le_bytes().to_vec();
                bytes.extend_from_slice(&velocity.to_le_bytes());
                bytes.extend_from_slice(&goal[i].to_le_bytes());
                (ids[i], bytes)
            })
            .collect();
        self.send(&packet::sync_write(ct::PROFILE_ACCELERATION.address, 12, &data))?;
        self.track = Track { from, goal, halted: false };
        Ok(())
    }

    fn halt(&mut self) -> DeviceResult<()> {
        let present = self.present_steps()?;
        self.write_goals(present)?;
        self.track = Track { from: present, goal: present, halted: true };
        Ok(())
    }

    fn home(&mut self, speed_rad_per_sec: f64, accel_rad_per_sec2: f64) -> DeviceResult<()> {
        self.start_move(&MoveCommand { pan_rad: 0.0, tilt_rad: 0.0, speed_rad_per_sec, accel_rad_per_sec2 })
    }

    fn set_soft_limits(&mut self, limits: PanTiltLimits) -> DeviceResult<()> {
        let h = self.hard;
        for (name, soft, hard) in [("pan_deg", limits.pan, h.pan), ("tilt_deg", limits.tilt, h.tilt)] {
            if !(soft.min_rad < soft.max_rad && hard.encloses(&soft)) {
                let requested = if soft.min_rad < hard.min_rad { soft.min_rad } else { soft.max_rad };
                return Err(self.limit_error(name, requested.to_degrees(), hard.min_rad.to_degrees(), hard.max_rad.to_degrees()));
            }
        }
        if !(limits.max_speed_rad_per_sec > 0.0 && limits.max_speed_rad_per_sec <= h.max_speed_rad_per_sec) {
            return Err(self.limit_error("speed_deg_per_sec", limits.max_speed_rad_per_sec.to_degrees(), 0.0, h.max_speed_rad_per_sec.to_degrees()));
        }
        if !(limits.max_accel_rad_per_sec2 > 0.0 && limits.max_accel_rad_per_sec2 <= h.max_accel_rad_per_sec2) {
            return Err(self.limit_error("accel_deg_per_sec2", limits.max_accel_rad_per_sec2.to_degrees(), 0.0, h.max_accel_rad_per_sec2.to_degrees()));
        }
        self.soft = limits;
        Ok(())
    }

    fn set_torque(&mut self, enabled: bool) -> DeviceResult<()> {
        if enabled {
            return self.hold_then_torque_on();
        }
        for id in self.ids() {
            self.write_one(id, ct::TORQUE_ENABLE, 0, "torque off")?;
        }
        Ok(())
    }
}
