//! X-series control table (XM430-W350, XL430-W250 and kin) and its units.
//!
//! Radians inside: position 2048 (the middle of a turn) is 0 rad unless a servo is
//! given another zero position, so the servo's natural range 0..4095 maps to
//! [-π, π). Positive radians are increasing positions (counter-clockwise seen from
//! the horn, in the default drive mode).

use std::f64::consts::TAU;

/// A register: its address and its width in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Register {
    pub address: u16,
    pub size: u16,
}

const fn reg(address: u16, size: u16) -> Register {
    Register { address, size }
}

pub const MODEL_NUMBER: Register = reg(0, 2);
pub const FIRMWARE_VERSION: Register = reg(6, 1);
pub const ID: Register = reg(7, 1);
pub const BAUD_RATE: Register = reg(8, 1);
pub const RETURN_DELAY_TIME: Register = reg(9, 1);
pub const DRIVE_MODE: Register = reg(10, 1);
pub const OPERATING_MODE: Register = reg(11, 1);
pub const HOMING_OFFSET: Register = reg(20, 4);
pub const MOVING_THRESHOLD: Register = reg(24, 4);
pub const VELOCITY_LIMIT: Register = reg(44, 4);
pub const MAX_POSITION_LIMIT: Register = reg(48, 4);
pub const MIN_POSITION_LIMIT: Register = reg(52, 4);
pub const TORQUE_ENABLE: Register = reg(64, 1);
pub const LED: Register = reg(65, 1);
pub const STATUS_RETURN_LEVEL: Register = reg(68, 1);
pub const HARDWARE_ERROR_STATUS: Register = reg(70, 1);
pub const GOAL_VELOCITY: Register = reg(104, 4);
pub const PROFILE_ACCELERATION: Register = reg(108, 4);
pub const PROFILE_VELOCITY: Register = reg(112, 4);
pub const GOAL_POSITION: Register = reg(116, 4);
pub const MOVING: Register = reg(122, 1);
pub const MOVING_STATUS: Register = reg(123, 1);
pub const PRESENT_CURRENT: Register = reg(126, 2);
pub const PRESENT_VELOCITY: Register = reg(128, 4);
pub const PRESENT_POSITION: Register = reg(132, 4);
pub const PRESENT_INPUT_VOLTAGE: Register = reg(144, 2);
pub const PRESENT_TEMPERATURE: Register = reg(146, 1);

/// Bytes in the table (the last register ends at 147).
pub const TABLE_SIZE: usize = 147;
/// Registers below Torque Enable are EEPROM: writable only with torque off.
pub const EEPROM_END: u16 = TORQUE_ENABLE.address;

/// Operating Mode value for (single-turn) position control, the one this driver needs.
pub const POSITION_CONTROL_MODE: u8 = 3;

/// Model numbers of the X-series servos this crate knows by name.
pub fn model_name(model_number: u16) -> &'static str {
    match model_number {
        1020 => "XM430-W350",
        1030 => "XM430-W210",
        1060 => "XL430-W250",
        1000 => "XH430-W350",
        1010 => "XH430-W210",
        _ => "unknown Dynamixel",
    }
}

/// Hardware Error Status bits, for fault messages.
pub fn hardware_error_text(status: u8) -> String {
    const BITS: [(u8, &str); 5] = [
        (0x01, "input voltage"),
        (0x04, "overheating"),
        (0x08, "motor encoder"),
        (0x10, "electrical shock"),
        (0x20, "overload"),
    ];
    let named: Vec<&str> = BITS.iter().filter(|(bit, _)| status & bit != 0).map(|(_, name)| *name).collect();
    if named.is_empty() {
        format!("hardware error status {status:#04X}")
    } else {
        format!("hardware error status {status:#04X} ({})", named.join(", "))
    }
}

pub const POSITIONS_PER_TURN: f64 = 4096.0;
/// The position this crate calls 0 rad by default.
pub const DEFAULT_ZERO_POSITION: i32 = 2048;
/// One unit of Profile Velocity / Velocity Limit: 0.229 rev/min.
pub const VELOCITY_UNIT_RAD_PER_SEC: f64 = 0.229 * TAU / 60.0;
/// One unit of Profile Acceleration: 214.577 rev/min².
pub const ACCEL_UNIT_RAD_PER_SEC2: f64 = 214.577 * TAU / 3600.0;
/// Largest Profile Acceleration value the X-series accepts.
pub const MAX_PROFILE_ACCELERATION: u32 = 32767;

pub fn position_to_rad(position: i32, zero_position: i32) -> f64 {
    (position - zero_position) as f64 * TAU / POSITIONS_PER_TURN
}

/// Nearest position to an angle (the encoder's quantisation).
pub fn rad_to_position(angle_rad: f64, zero_position: i32) -> i32 {
    (angle_rad * POSITIONS_PER_TURN / TAU).round() as i32 + zero_position
}

/// Profile Velocity for a speed. Never 0: on an X-series 0 means "no limit".
pub fn rad_per_sec_to_profile_velocity(speed_rad_per_sec: f64) -> u32 {
    ((speed_rad_per_sec / VELOCITY_UNIT_RAD_PER_SEC).round().max(1.0)).min(u32::MAX as f64) as u32
}

pub fn profile_velocity_to_rad_per_sec(units: u32) -> f64 {
    units as f64 * VELOCITY_UNIT_RAD_PER_SEC
}

/// Profile Acceleration for an acceleration, in 1..=32767 (0 would mean "no limit").
pub fn rad_per_sec2_to_profile_acceleration(accel_rad_per_sec2: f64) -> u32 {
    (accel_rad_per_sec2 / ACCEL_UNIT_RAD_PER_SEC2).round().clamp(1.0, MAX_PROFILE_ACCELERATION as f64) as u32
}

pub fn profile_acceleration_to_rad_per_sec2(units: u32) -> f64 {
    units as f64 * ACCEL_UNIT_RAD_PER_SEC2
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn positions_map_to_radians_around_the_zero_position() {
        assert_eq!(position_to_rad(2048, DEFAULT_ZERO_POSITION), 0.0);
        assert!((position_to_rad(3072, DEFAULT_ZERO_POSITION) - PI / 2.0).abs() < 1e-12);
        assert!((position_to_rad(0, DEFAULT_ZERO_POSITION) + PI).abs() < 1e-12);
        assert_eq!(rad_to_position(-PI / 2.0, DEFAULT_ZERO_POSITION), 1024);
        assert_eq!(rad_to_position(0.0, 1000), 1000, "a documented offset moves the zero");
        for p in [0, 1, 2047, 2048, 4095] {
            assert_eq!(rad_to_position(position_to_rad(p, 2048), 2048), p);
        }
    }

    #[test]
    fn profile_units_convert_both_ways() {
        // 0.229 rev/min = 0.023981 rad/s; 214.577 rev/min² = 0.374508 rad/s².
        assert!((VELOCITY_UNIT_RAD_PER_SEC - 0.023981).abs() < 1e-6);
        assert!((ACCEL_UNIT_RAD_PER_SEC2 - 0.374508).abs() < 1e-6);
        assert_eq!(rad_per_sec_to_profile_velocity(1.0), 42);
        assert!((profile_velocity_to_rad_per_sec(42) - 1.0).abs() < VELOCITY_UNIT_RAD_PER_SEC);
        assert_eq!(rad_per_sec_to_profile_velocity(0.0), 1, "0 would mean unlimited");
        assert_eq!(rad_per_sec2_to_profile_acceleration(4.0), 11);
        assert_eq!(rad_per_sec2_to_profile_acceleration(1e9), MAX_PROFILE_ACCELERATION);
        assert!((profile_acceleration_to_rad_per_sec2(11) - 4.0).abs() < ACCEL_UNIT_RAD_PER_SEC2);
    }

    #[test]
    fn hardware_errors_are_named() {
        assert_eq!(hardware_error_text(0x20), "hardware error status 0x20 (overload)");
        assert!(hardware_error_text(0x05).contains("input voltage, overheating"));
    }
}
