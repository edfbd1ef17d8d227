//! Conversions between radians (everything above the driver) and the unit's own
//! positions (encoder steps of `arcsec_per_position` each). Positions are integers:
//! a move goes to a whole step, and completion is judged on steps, never on floats.

/// Arc-seconds in one radian.
const ARCSEC_PER_RAD: f64 = 180.0 / std::f64::consts::PI * 3600.0;

/// One axis's step size, as read from the unit (`PR`, `TR`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    pub arcsec_per_position: f64,
}

impl Resolution {
    pub fn rad_per_position(self) -> f64 {
        self.arcsec_per_position / ARCSEC_PER_RAD
    }
    /// The nearest whole position to an angle (rounded, so a round trip is exact).
    pub fn positions_from_rad(self, angle_rad: f64) -> i64 {
        (angle_rad / self.rad_per_position()).round() as i64
    }
    pub fn rad_from_positions(self, positions: i64) -> f64 {
        positions as f64 * self.rad_per_position()
    }
    /// A rate (speed in pos/s, acceleration in pos/s²) to radians per second (squared).
    pub fn rad_rate_from_positions(self, positions_per_sec: f64) -> f64 {
        positions_per_sec * self.rad_per_position()
    }
    /// A rate in radians to whole positions, at least one (the unit refuses zero).
    pub fn positions_rate_from_rad(self, rad_per_sec: f64) -> i64 {
        ((rad_per_sec / self.rad_per_position()).round() as i64).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d46_steps_convert_both_ways_and_round_to_whole_positions() {
        let r = Resolution { arcsec_per_position: 185.1428 };
        assert!((r.rad_from_positions(3090).to_degrees() - 158.9).abs() < 0.05);
        assert_eq!(r.positions_from_rad(r.rad_from_positions(-907)), -907);
        // 0.4 of a step rounds down, 0.6 rounds up.
        assert_eq!(r.positions_from_rad(r.rad_per_position() * 10.4), 10);
        assert_eq!(r.positions_from_rad(r.rad_per_position() * 10.6), 11);
        assert_eq!(r.positions_rate_from_rad(0.0), 1);
    }
}
