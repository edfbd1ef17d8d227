//! The tone map of every 8-bit picture of an SLF (`vilcap render`'s PNG preview, the
//! viewer's window and screenshot): Reinhard's `x / (1 + x)` after an exposure, then
//! sRGB's curve. shaders/slf_view.wgsl does the same in the fragment shader.

/// The exposure that maps the median of the lit values (positive, finite) to 1, which
/// Reinhard's curve shows at half brightness; 1 when nothing is lit.
pub fn auto_exposure(values: impl IntoIterator<Item = f32>) -> f64 {
    let mut lit: Vec<f32> = values.into_iter().filter(|g| *g > 0.0 && g.is_finite()).collect();
    if lit.is_empty() {
        return 1.0;
    }
    let mid = lit.len() / 2;
    let (_, median, _) = lit.select_nth_unstable_by(mid, f32::total_cmp);
    1.0 / *median as f64
}

/// One linear value as an 8-bit sRGB level.
pub fn encode(v: f32, exposure: f64) -> u8 {
    let x = (v as f64 * exposure).max(0.0);
    let t = if x.is_finite() { x / (1.0 + x) } else { 1.0 };
    let s = if t <= 0.0031308 { 12.92 * t } else { 1.055 * t.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Linear RGB pixels as tightly packed RGB8.
pub fn rgb8(rgb: &[[f32; 3]], exposure: f64) -> Vec<u8> {
    rgb.iter().flat_map(|p| p.map(|v| encode(v, exposure))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_maps_to_half_of_reinhard_and_black_stays_black() {
        let e = auto_exposure([0.0, 2.0, 4.0, 8.0, f32::NAN]);
        assert_eq!(e, 0.25);
        // 0.5 in sRGB is level 188.
        assert_eq!(encode(4.0, e), 188);
        assert_eq!(encode(0.0, e), 0);
        assert_eq!(encode(f32::INFINITY, 1.0), 255);
        assert_eq!(auto_exposure([]), 1.0);
    }
}
