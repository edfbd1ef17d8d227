//! What configuration reads from the unit, in the unit's own positions.

use crate::units::Resolution;

/// One axis as the unit reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisFacts {
    pub resolution: Resolution,
    /// Enforced limits (`PN`/`PX`, `TN`/`TX`), positions.
    pub min_pos: i64,
    pub max_pos: i64,
    /// Upper speed limit (`PU`/`TU`), pos/s.
    pub max_speed_pos_per_sec: i64,
    /// Base (`PB`) and lower (`PL`) speed, pos/s, where the firmware answers them.
    pub base_speed_pos_per_sec: Option<i64>,
    pub lower_speed_pos_per_sec: Option<i64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct UnitFacts {
    pub pan: AxisFacts,
    pub tilt: AxisFacts,
    /// The reply to `V`, verbatim.
    pub version: String,
}

/// The two axes, for commands and for naming an axis in an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    Pan,
    Tilt,
}

impl Axis {
    /// The command letter's prefix: `P` or `T`.
    pub fn letter(self) -> char {
        match self {
            Axis::Pan => 'P',
            Axis::Tilt => 'T',
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Axis::Pan => "pan",
            Axis::Tilt => "tilt",
        }
    }
    /// `PP` for (Pan, 'P'), `TS` for (Tilt, 'S').
    pub fn command(self, suffix: &str) -> String {
        format!("{}{suffix}", self.letter())
    }
}
