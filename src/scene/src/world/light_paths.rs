//! `[world.light_paths]`: which light the twin renders (and an exported scene states),
//! each with an off switch (design/image-formation.md). The same choice holds for the
//! twin's images and its ground truth.
//!
//! `path_depth` counts the surface interactions of a path from the screen to the
//! camera: 1 is direct lighting of the object only; each bounce (object to itself, off
//! the board, off the room) needs one more.
//!
//! The room (`room_bounce`) is a diffuse enclosure of mean reflectance
//! `room_reflectance_fraction` and inner area `room_area_m2`, lit by what the screen
//! sends into it (docs/twin.md, The room).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightPaths {
    pub black_level: bool,
    pub flare: bool,
    pub screen_spreading: bool,
    /// Corner screens: each wall lighting the other.
    pub corner_interreflection: bool,
    pub object_interreflection: bool,
    pub board_bounce: bool,
    pub room_bounce: bool,
    /// The room's mean diffuse reflectance (walls, floor, ceiling, drapes), in [0, 0.95].
    pub room_reflectance_fraction: f64,
    /// The room's inner surface area, m².
    pub room_area_m2: f64,
    pub path_depth: u32,
}

impl Default for LightPaths {
    fn default() -> Self {
        LightPaths {
            black_level: true,
            flare: true,
            screen_spreading: true,
            corner_interreflection: true,
            object_interreflection: true,
            board_bounce: true,
            room_bounce: false,
            // A lab draped in black: 5 % over the surface of a 4 × 4 × 2.5 m room.
            room_reflectance_fraction: 0.05,
            room_area_m2: 72.0,
            path_depth: 3,
        }
    }
}
