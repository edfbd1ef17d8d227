//! HDR levels (image-formation.md, HDR levels): a probe's range does not fit an 8-bit
//! projector, so each pixel's value `q` (per projector primary, in units of the
//! primary's full-drive light) is shown as `Σ_L 10^L Λ_L` over exposure levels `L`.
//!
//! The split starts at the pixel's own level, the lowest `L` with `q ≤ 10^L`, shows
//! there the largest value the pixel can actually show (`ĝ_k`, not `k/255`), and carries
//! only the rounded-down residual to lower levels. Splitting from the top level down
//! instead puts most of every value at the projector's knee, where its error is
//! multiplied by `10^L`.

mod range;
mod showable;
mod split;
mod stats;

#[cfg(test)]
mod tests;

pub use range::{LevelRange, LevelRangeError};
pub use showable::{gamma_with_knee_response, Showable, ShowableError};
pub use split::{own_level, split_primary, split_primary_top_down, PrimarySplit, SplitFloat, MAX_LEVELS};
pub use stats::{split_max_error_local_steps, SplitCounts, SplitErrorScan};
