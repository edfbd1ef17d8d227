//! The `p` overlay: ψ from the file where it holds ψ (format version 2's quality
//! atlas), else the file's sampling density as a proxy for ψ_h.
//!
//! ψ's colour map (shaders/slf_view.wgsl draws it; [`psi_colour`] is its CPU
//! reference), in place of the radiance: `t = clamp(ψ / √2, 0, 1)` on ψ's whole range,
//! 0 (well sampled and predicted) to √2 (never seen), linear between the stops
//! [`PSI_STOPS`] at t = 0, ¼, ½, ¾, 1 — dark blue `(0, 0, ½)`, azure `(0, ½, 1)`,
//! pale green `(½, 1, ½)`, orange `(1, ½, 0)`, red `(1, 0, 0)` — stored as 8-bit levels
//! (`round(255 c)`, no tone map). So ψ = 0.35 is azure, 0.71 pale green, 1.06 orange.
//! A vertex whose ψ is NaN (not known) is mid-grey `(½, ½, ½)`; across a triangle ψ is
//! blended over the corners that know it, as the radiance is, and then mapped.

use crate::live::Loaded;
use vilcap_slf::format::PSI_MAX;

/// What the overlay shows this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overlay {
    Off,
    /// ψ per vertex from the file's quality atlas.
    Psi,
    /// The file holds no ψ: its sampling density toward the eye (a proxy for ψ_h).
    Density,
}

impl Overlay {
    /// The overlay `on` shows for `loaded`: ψ when the file holds it.
    pub fn choose(on: bool, loaded: &Loaded) -> Overlay {
        match (on, loaded.quality.is_some()) {
            (false, _) => Overlay::Off,
            (true, true) => Overlay::Psi,
            (true, false) => Overlay::Density,
        }
    }

    /// The shader's mode (its uniform's `overlay.x`).
    pub fn mode(self) -> f32 {
        match self {
            Overlay::Off => 0.0,
            Overlay::Density => 1.0,
            Overlay::Psi => 2.0,
        }
    }

    /// What it shows, for the window's title and the screenshot's line.
    pub fn describe(self) -> &'static str {
        match self {
            Overlay::Off => "off",
            Overlay::Psi => "ψ from the file (dark blue 0, azure, green, orange, red √2: never seen; grey: unknown)",
            Overlay::Density => "sampling density, a proxy for ψ_h: the file holds no ψ (red: undersampled)",
        }
    }
}

/// The colour map's stops at `t = ψ / √2` = 0, ¼, ½, ¾, 1 (the shader's own copy
/// must match).
pub const PSI_STOPS: [[f32; 3]; 5] = [[0.0, 0.0, 0.5], [0.0, 0.5, 1.0], [0.5, 1.0, 0.5], [1.0, 0.5, 0.0], [1.0, 0.0, 0.0]];

/// The colour of `ψ` before 8-bit storage (see the module's text); `None`: not known.
pub fn psi_colour(psi: Option<f32>) -> [f32; 3] {
    match psi.filter(|p| !p.is_nan()) {
        Some(p) => {
            let x = (p / PSI_MAX as f32).clamp(0.0, 1.0) * 4.0;
            let i = (x.floor() as usize).min(3);
            let f = x - i as f32;
            std::array::from_fn(|c| PSI_STOPS[i][c] * (1.0 - f) + PSI_STOPS[i + 1][c] * f)
        }
        None => [0.5; 3],
    }
}

/// [`psi_colour`] as the 8-bit levels a picture holds.
pub fn psi_rgb8(psi: Option<f32>) -> [u8; 3] {
    psi_colour(psi).map(|c| (c * 255.0).round().clamp(0.0, 255.0) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_colour_map_runs_from_dark_blue_to_red_and_grey_is_unknown() {
        let m = PSI_MAX as f32;
        assert_eq!(psi_rgb8(Some(0.0)), [0, 0, 128]);
        assert_eq!(psi_rgb8(Some(-1.0)), [0, 0, 128]);
        assert_eq!(psi_rgb8(Some(m / 4.0)), [0, 128, 255]);
        assert_eq!(psi_rgb8(Some(m / 2.0)), [128, 255, 128]);
        assert_eq!(psi_rgb8(Some(3.0 * m / 4.0)), [255, 128, 0]);
        assert_eq!(psi_rgb8(Some(m)), [255, 0, 0]);
        assert_eq!(psi_rgb8(Some(m / 8.0)), [0, 64, 191]);
        assert_eq!(psi_rgb8(Some(9.0)), [255, 0, 0]);
        assert_eq!(psi_rgb8(Some(f32::NAN)), [128, 128, 128]);
        assert_eq!(psi_rgb8(None), [128, 128, 128]);
    }
}
