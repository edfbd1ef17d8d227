//! `[world.witness]`: the card behind a baffle that the frame code's projector cells
//! light (the rig's `[sync]` says where the cells are and where each camera sees them).
//! The twin intercepts those cells' light before the screen — it never reaches the
//! object — and draws the card into each camera's image.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WitnessSpec {
    /// The card's radiance under a lit cell at full drive, in the twin cameras' units
    /// (1: a white Lambertian object under the full-white screen); through the
    /// projector's response and mixing like any other of its light.
    pub card_radiance_rel: f64,
}
