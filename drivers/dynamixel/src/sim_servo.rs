//! One simulated X-series servo: its control table as bytes, and its motion computed
//! from the clock (a trapezoid set by Profile Velocity and Profile Acceleration), so
//! nothing here sleeps and a virtual clock drives it as well as the wall.

use crate::control_table as ct;
use crate::packet::ErrorKind;
use vilcap_api::{trapezoid_duration_secs, trapezoid_position_rad, ClockTime};

/// What a simulated servo is at power-up.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoConfig {
    pub id: u8,
    pub model_number: u16,
    pub firmware: u8,
    pub min_position: i32,
    pub max_position: i32,
    pub initial_position: i32,
    /// What Goal Position holds at power-up. Deliberately not the present position by
    /// default: a driver that enables torque without first setting the goal makes
    /// the simulated servo jump, and the compliance suite sees it.
    pub initial_goal_position: i32,
    /// Velocity Limit, in 0.229 rev/min.
    pub velocity_limit: u32,
    /// Play between the horn (where the encoder sits) and the load it carries, in
    /// encoder steps: after a change of direction the first `backlash_steps` of horn
    /// travel do not move the load. The encoder cannot see it; the approach direction
    /// of a plan exists because of it.
    pub backlash_steps: f64,
}

/// Hardware Error Status bit a stall sets (overload).
pub const STALL_HARDWARE_ERROR: u8 = 0x20;

#[derive(Debug, Clone, Copy)]
struct Motion {
    from_steps: f64,
    to_steps: f64,
    start: ClockTime,
    speed_steps_per_sec: f64,
    accel_steps_per_sec2: f64,
}

impl Motion {
    fn duration_secs(&self) -> f64 {
        trapezoid_duration_secs(self.to_steps - self.from_steps, self.speed_steps_per_sec, self.accel_steps_per_sec2)
    }
    fn at(&self, now: ClockTime) -> f64 {
        let t = now.secs_since(self.start);
        self.from_steps + trapezoid_position_rad(self.to_steps - self.from_steps, self.speed_steps_per_sec, self.accel_steps_per_sec2, t)
    }
    fn done(&self, now: ClockTime) -> bool {
        now.secs_since(self.start) >= self.duration_secs()
    }
}

#[derive(Debug)]
pub(crate) struct SimServo {
    pub config: ServoConfig,
    table: [u8; ct::TABLE_SIZE],
    /// Where the horn is when no motion runs (continuous; the encoder rounds it).
    rest_steps: f64,
    motion: Option<Motion>,
    stalled: bool,
    /// Where the carried load is (continuous steps), inside the backlash band.
    load_steps: f64,
}

fn put(table: &mut [u8], reg: ct::Register, value: u32) {
    let a = reg.address as usize;
    table[a..a + reg.size as usize].copy_from_slice(&value.to_le_bytes()[..reg.size as usize]);
}

fn get(table: &[u8], reg: ct::Register) -> u32 {
    let a = reg.address as usize;
    let mut b = [0u8; 4];
    b[..reg.size as usize].copy_from_slice(&table[a..a + reg.size as usize]);
    u32::from_le_bytes(b)
}

/// Steps per second (or per second²) of one profile unit; `0` means "no limit" on an
/// X-series, modelled as a practically instant move.
fn per_sec(units: u32, unit_rad: f64, unlimited: f64) -> f64 {
    if units == 0 {
        unlimited
    } else {
        units as f64 * unit_rad * ct::POSITIONS_PER_TURN / std::f64::consts::TAU
    }
}

/// Registers nobody may write: model information and firmware, the hardware error
/// status, and the read-only RAM from Realtime Tick (120) on.
fn read_only(address: usize) -> bool {
    address < ct::ID.address as usize || address == ct::HARDWARE_ERROR_STATUS.address as usize || address >= 120
}

impl SimServo {
    pub fn new(config: ServoConfig) -> Self {
        let mut table = [0u8; ct::TABLE_SIZE];
        put(&mut table, ct::MODEL_NUMBER, config.model_number as u32);
        put(&mut table, ct::FIRMWARE_VERSION, config.firmware as u32);
        put(&mut table, ct::ID, config.id as u32);
        put(&mut table, ct::BAUD_RATE, 1); // 57600
        put(&mut table, ct::RETURN_DELAY_TIME, 250);
        put(&mut table, ct::OPERATING_MODE, ct::POSITION_CONTROL_MODE as u32);
        put(&mut table, ct::MOVING_THRESHOLD, 10);
        put(&mut table, ct::VELOCITY_LIMIT, config.velocity_limit);
        put(&mut table, ct::MAX_POSITION_LIMIT, config.max_position as u32);
        put(&mut table, ct::MIN_POSITION_LIMIT, config.min_position as u32);
        put(&mut table, ct::STATUS_RETURN_LEVEL, 2);
        put(&mut table, ct::GOAL_POSITION, config.initial_goal_position as u32);
        put(&mut table, ct::PRESENT_INPUT_VOLTAGE, 120);
        put(&mut table, ct::PRESENT_TEMPERATURE, 30);
        let rest_steps = config.initial_position as f64;
        // At power-up the play is taken up from below (a stated choice).
        let load_steps = rest_steps - config.backlash_steps;
        let mut servo = SimServo { config, table, rest_steps, motion: None, stalled: false, load_steps };
        servo.refresh(ClockTime::ZERO);
        servo
    }

    fn current_steps(&self, now: ClockTime) -> f64 {
        match (self.motion, self.stalled) {
            (Some(m), false) => m.at(now),
            _ => self.rest_steps,
        }
    }

    /// Bring the read-only state up to `now`: finish a motion that is done, and write
    /// position, moving flags and hardware status into the table.
    pub fn refresh(&mut self, now: ClockTime) {
        if let Some(m) = self.motion {
            if !self.stalled && m.done(now) {
                self.rest_steps = m.to_steps;
                self.motion = None;
            }
        }
        let horn = self.current_steps(now);
        // Within one motion the horn moves one way, so clamping the load into the band
        // at each refresh is exact; a reversal only happens between motions.
        let b = self.config.backlash_steps;
        self.load_steps = self.load_steps.clamp(horn - b, horn + b);
        let present = horn.round() as i32;
        let moving = self.motion.is_some();
        put(&mut self.table, ct::PRESENT_POSITION, present as u32);
        put(&mut self.table, ct::MOVING, moving as u32);
        put(&mut self.table, ct::MOVING_STATUS, if moving { 0x02 } else { 0x01 });
        put(&mut self.table, ct::HARDWARE_ERROR_STATUS, if self.stalled { STALL_HARDWARE_ERROR as u32 } else { 0 });
    }

    pub fn hardware_alert(&self) -> bool {
        self.table[ct::HARDWARE_ERROR_STATUS.address as usize] != 0
    }
    pub fn torque_enabled(&self) -> bool {
        self.table[ct::TORQUE_ENABLE.address as usize] != 0
    }
    pub fn present_position(&self) -> i32 {
        get(&self.table, ct::PRESENT_POSITION) as i32
    }
    pub fn goal_position(&self) -> i32 {
        get(&self.table, ct::GOAL_POSITION) as i32
    }
    pub fn moving(&self) -> bool {
        self.motion.is_some()
    }
    /// Where the load is (continuous encoder steps), which the encoder does not report.
    pub fn load_steps(&self) -> f64 {
        self.load_steps
    }

    pub fn read(&mut self, address: u16, length: u16, now: ClockTime) -> Result<Vec<u8>, ErrorKind> {
        let (a, n) = (address as usize, length as usize);
        if n == 0 || a + n > ct::TABLE_SIZE {
            return Err(ErrorKind::DataRange);
        }
        self.refresh(now);
        Ok(self.table[a..a + n].to_vec())
    }

    pub fn write(&mut self, address: u16, data: &[u8], now: ClockTime) -> Result<(), ErrorKind> {
        let a = address as usize;
        if data.is_empty() || a + data.len() > ct::TABLE_SIZE {
            return Err(ErrorKind::DataRange);
        }
        if (a..a + data.len()).any(read_only) {
            return Err(ErrorKind::Access);
        }
        if address < ct::EEPROM_END && self.torque_enabled() {
            return Err(ErrorKind::Access);
        }
        let goal_at = ct::GOAL_POSITION.address as usize;
        let writes_goal = a <= goal_at && goal_at + 4 <= a + data.len();
        if writes_goal {
            let o = goal_at - a;
            let goal = i32::from_le_bytes([data[o], data[o + 1], data[o + 2], data[o + 3]]);
            if goal < self.config.min_position || goal > self.config.max_position {
                return Err(ErrorKind::DataLimit);
            }
        }
        self.refresh(now);
        let torque_was = self.torque_enabled();
        self.table[a..a + data.len()].copy_from_slice(data);
        let torque_is = self.torque_enabled();
        match (torque_was, torque_is) {
            // Torque on: the servo heads for whatever Goal Position holds.
            (false, true) => self.start_motion(now),
            // Torque off: the horn stays where it is (on a whole step, as the encoder
            // reads it, so a later torque-on holds it without creeping).
            (true, false) => {
                self.rest_steps = self.current_steps(now).round();
                self.motion = None;
            }
            // A goal written with torque off is stored and ignored until torque on.
            (true, true) if writes_goal => self.start_motion(now),
            _ => {}
        }
        self.refresh(now);
        Ok(())
    }

    fn start_motion(&mut self, now: ClockTime) {
        let from = self.current_steps(now);
        self.rest_steps = from;
        let to = self.goal_position() as f64;
        self.motion = Some(Motion {
            from_steps: from,
            to_steps: to,
            start: now,
            speed_steps_per_sec: per_sec(get(&self.table, ct::PROFILE_VELOCITY), ct::VELOCITY_UNIT_RAD_PER_SEC, 1e9),
            accel_steps_per_sec2: per_sec(get(&self.table, ct::PROFILE_ACCELERATION), ct::ACCEL_UNIT_RAD_PER_SEC2, 1e12),
        });
    }

    /// Stall or free the horn: stalled, it stays where it is, a pending goal is never
    /// reached (Moving stays set) and Hardware Error Status reports an overload.
    pub fn set_stalled(&mut self, stalled: bool, now: ClockTime) {
        self.refresh(now);
        if stalled && !self.stalled {
            self.rest_steps = self.current_steps(now);
        }
        self.stalled = stalled;
        if !stalled && self.motion.is_some() {
            self.start_motion(now);
        }
        self.refresh(now);
    }

    /// Turn the horn by hand (only with torque off, as with a real servo).
    pub fn turn_by_hand(&mut self, position: i32, now: ClockTime) -> bool {
        if self.torque_enabled() {
            return false;
        }
        self.rest_steps = position as f64;
        self.refresh(now);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn servo() -> SimServo {
        SimServo::new(ServoConfig {
            id: 1,
            model_number: 1020,
            firmware: 45,
            min_position: 1024,
            max_position: 3072,
            initial_position: 2100,
            initial_goal_position: 2048,
            velocity_limit: 200,
            backlash_steps: 0.0,
        })
    }

    fn t(secs: f64) -> ClockTime {
        ClockTime::from_secs_f64(secs)
    }

    #[test]
    fn backlash_swallows_the_first_travel_after_a_change_of_direction() {
        let mut s = SimServo::new(ServoConfig { backlash_steps: 5.0, ..servo().config });
        s.write(ct::TORQUE_ENABLE.address, &[1], t(0.0)).unwrap();
        let start = s.present_position() as f64;
        s.write(ct::GOAL_POSITION.address, &((start as i32 + 100) as u32).to_le_bytes(), t(0.0)).unwrap();
        s.refresh(t(60.0));
        assert_eq!(s.load_steps(), start + 100.0 - 5.0, "moving up, the load trails by the play");
        s.write(ct::GOAL_POSITION.address, &((start as i32 + 96) as u32).to_le_bytes(), t(60.0)).unwrap();
        s.refresh(t(120.0));
        assert_eq!(s.present_position() as f64, start + 96.0);
        assert_eq!(s.load_steps(), start + 95.0, "4 steps back inside the 10-step band moved the load not at all");
        s.write(ct::GOAL_POSITION.address, &((start as i32 + 80) as u32).to_le_bytes(), t(120.0)).unwrap();
        s.refresh(t(180.0));
        assert_eq!(s.load_steps(), start + 85.0, "then it is pushed from the other side");
    }

    #[test]
    fn a_goal_is_reached_along_the_profile_and_moving_clears() {
        let mut s = servo();
        s.write(ct::TORQUE_ENABLE.address, &[1], t(0.0)).unwrap();
        s.write(ct::GOAL_POSITION.address, &2100u32.to_le_bytes(), t(0.0)).unwrap();
        // 42 units ≈ 1.007 rad/s ≈ 656 steps/s; 11 units ≈ 4.12 rad/s² ≈ 2684 steps/s².
        s.write(ct::PROFILE_ACCELERATION.address, &11u32.to_le_bytes(), t(0.0)).unwrap();
        s.write(ct::PROFILE_VELOCITY.address, &42u32.to_le_bytes(), t(0.0)).unwrap();
        s.write(ct::GOAL_POSITION.address, &3000u32.to_le_bytes(), t(1.0)).unwrap();
        s.refresh(t(1.5));
        let mid = s.present_position();
        assert!(s.moving() && mid > 2100 && mid < 3000, "part-way at {mid}");
        s.refresh(t(10.0));
        assert_eq!((s.present_position(), s.moving()), (3000, false));
    }

    #[test]
    fn goals_beyond_the_limits_and_eeprom_with_torque_on_are_refused() {
        let mut s = servo();
        assert_eq!(s.write(ct::GOAL_POSITION.address, &3073u32.to_le_bytes(), t(0.0)), Err(ErrorKind::DataLimit));
        assert_eq!(s.write(ct::MODEL_NUMBER.address, &[0, 0], t(0.0)), Err(ErrorKind::Access));
        s.write(ct::TORQUE_ENABLE.address, &[1], t(0.0)).unwrap();
        assert_eq!(s.write(ct::OPERATING_MODE.address, &[1], t(0.0)), Err(ErrorKind::Access));
        assert_eq!(s.read(140, 10, t(0.0)), Err(ErrorKind::DataRange));
    }

    #[test]
    fn torque_off_ignores_goals_and_torque_on_heads_for_the_stored_goal() {
        let mut s = servo();
        s.write(ct::PROFILE_VELOCITY.address, &42u32.to_le_bytes(), t(0.0)).unwrap();
        s.write(ct::GOAL_POSITION.address, &2500u32.to_le_bytes(), t(0.0)).unwrap();
        s.refresh(t(5.0));
        assert_eq!((s.present_position(), s.moving()), (2100, false));
        s.write(ct::TORQUE_ENABLE.address, &[1], t(5.0)).unwrap();
        s.refresh(t(5.1));
        assert!(s.moving() && s.present_position() > 2100, "the stored goal is the jump a driver must prevent");
    }

    #[test]
    fn a_stall_freezes_the_horn_and_raises_the_alert() {
        let mut s = servo();
        s.write(ct::TORQUE_ENABLE.address, &[1], t(0.0)).unwrap();
        s.write(ct::PROFILE_VELOCITY.address, &42u32.to_le_bytes(), t(0.0)).unwrap();
        s.write(ct::GOAL_POSITION.address, &3000u32.to_le_bytes(), t(0.0)).unwrap();
        s.set_stalled(true, t(0.0));
        s.refresh(t(60.0));
        assert!(s.moving() && s.hardware_alert());
        assert!(s.present_position() < 2200);
    }
}
