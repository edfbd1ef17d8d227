//! `[world.light_paths]`: which light the twin renders (and an exported scene states),
//! each with an off switch (design/image-formation.md). The same choice holds for the
//! twin's images and its ground truth.
//!
//! `path_depth` counts the surface interactions of a path from the screen to the
//! camera: 1 is direct lighting of the object only; each bounce (object to itself, off
//! the board, off the room) needs one more.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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
            path_depth: 3,
        }
    }
}
