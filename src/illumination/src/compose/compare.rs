//! Comparing two composites of the same pose (the GPU's and the CPU reference's) in
//! what matters: the light each pixel shows over all levels, `Σ_L 10^L ĝ_{k_L}`, in
//! units of one drive step at the pixel's own level. (Drive by drive, the lowest levels
//! of a bright pixel hold its f32 rounding, which differs with a GPU's atan2 and sqrt.)

use super::frame::ComposeSetup;

/// Frames `[level_min ..= level_max]` (RGB8 each) from two composers; the worst
/// difference over pixels and primaries, in own-level drive steps.
pub fn max_error_steps(setup: &ComposeSetup, a: &[Vec<u8>], b: &[Vec<u8>]) -> f64 {
    let range = setup.range;
    let pixels = a.first().map_or(0, |f| f.len() / 3);
    let mut worst = 0f64;
    for i in 0..pixels {
        for primary in 0..3 {
            let shown = |frames: &[Vec<u8>]| -> (f64, Option<(i32, u8)>) {
                let mut sum = 0.0;
                let mut own = None;
                for (li, f) in frames.iter().enumerate() {
                    let level = range.min + li as i32;
                    let k = f[3 * i + primary];
                    sum += 10f64.powi(level) * f64::from(setup.showable.value(primary, k));
                    if k > 0 {
                        own = Some((level, k));
                    }
                }
                (sum, own)
            };
            let ((sa, own_a), (sb, own_b)) = (shown(a), shown(b));
            let step = |own: Option<(i32, u8)>| {
                own.map_or(f64::INFINITY, |(level, k)| {
                    let s = f64::from(setup.showable.step_above(primary, k)).max(f64::from(setup.showable.step_above(primary, k.saturating_sub(1))));
                    10f64.powi(level) * s
                })
            };
            let unit = step(own_a).min(step(own_b));
            let diff = (sa - sb).abs();
            let steps = if diff == 0.0 { 0.0 } else if unit.is_finite() { diff / unit } else { f64::INFINITY };
            worst = worst.max(steps);
        }
    }
    worst
}
