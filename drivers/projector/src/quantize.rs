//! Drive values to the 8-bit levels the output stores.
//!
//! Quantising once, here on the CPU, makes `round(v·255)` the definition everywhere:
//! the GPU then only moves exact k/255 values into an `Rgba8Unorm` target (no sRGB
//! encode, no filtering), which every conforming implementation stores back as k.
//! A GPU's own float→unorm rounding may differ at exact halves; ours is `f32::round`
//! (half away from zero), so 0.5 → 128.

use vilcap_api::FrameContent;

/// One drive value to its level: clamped to [0, 1] (NaN counts as 0, i.e. dark).
/// Out-of-range values are the planner's to count; the output just cannot show them.
pub fn level(v: f32) -> u8 {
    if v.is_nan() {
        return 0;
    }
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// An RGB drive triple to an RGBA8 texel (alpha opaque; it is not a projector primary).
pub fn texel(rgb: [f32; 3]) -> [u8; 4] {
    [level(rgb[0]), level(rgb[1]), level(rgb[2]), 255]
}

/// Tightly packed RGBA8 texels of a frame's content: one texel for `Uniform` (the
/// shader stretches a 1×1 source over the output), `width × height` for `Pixels`.
/// The caller has checked the pixel count.
pub fn rgba8(content: &FrameContent) -> Vec<u8> {
    match content {
        FrameContent::Uniform(v) => texel(*v).to_vec(),
        FrameContent::Pixels(p) => p.chunks_exact(3).flat_map(|px| texel([px[0], px[1], px[2]])).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_round_clamp_and_treat_nan_as_dark() {
        assert_eq!(level(0.0), 0);
        assert_eq!(level(1.0), 255);
        assert_eq!(level(0.5), 128);
        assert_eq!(level(100.0 / 255.0), 100);
        assert_eq!(level((100.4) / 255.0), 100);
        assert_eq!(level((100.6) / 255.0), 101);
        assert_eq!(level(-0.2), 0);
        assert_eq!(level(7.0), 255);
        assert_eq!(level(f32::NAN), 0);
    }

    #[test]
    fn every_level_k_over_255_maps_back_to_k() {
        for k in 0..=255u16 {
            assert_eq!(level(k as f32 / 255.0), k as u8);
        }
    }
}
