//! The screen's flat field `G(p)` on the twin, from the mirrored sphere's blocks.

use super::step::{StepContext, StepOutcome};

pub fn screen_flat_field(_ctx: &StepContext) -> Result<StepOutcome, String> {
    Err("screen-flat-field: not written yet".into())
}
