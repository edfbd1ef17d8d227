//! A flat printed target (a fiducial board, a chart) seen by a camera whose pose to it is
//! known: the images the board-pose tracker is judged on.
//!
//! The chain, per pixel, is the one `image-formation.md` gives for a camera, specialised
//! to a Lambertian plane under even light:
//!
//! 1. `lens`: each pixel's four corners (pixel (0, 0) is centred on (0, 0), so its
//!    corners are at ±½) through the *inverted* distortion to undistorted normalised
//!    rays, solved once per camera (`LensMap`).
//! 2. `render`: each corner's ray meets the target's plane; the pixel's reflectance is
//!    the exact area mean of the printed texels (and of the background beyond the print)
//!    over that quadrilateral footprint; then the optics' PSF, a Gaussian integrated over
//!    each pixel, with the edge replicated.
//! 3. `shot`: reflectance → photosite irradiance (photons per second for white, the
//!    lens's vignetting falling off with the squared radius, as the twin's camera has
//!    it) → the twin's sensor with photon, dark and read noise → the API's `Frame`.
//!
//! What is left out, and why it does not matter at a board's scale: the footprint's
//! edges are taken straight between the undistorted corners (their curvature over one
//! pixel is below 10⁻⁴ px for the lenses used here), and the mean is over area rather than
//! solid angle (the projective density varies by under 0.2 % across one pixel's
//! footprint at 0.5 m).

mod error;
mod lens;
mod render;
mod shot;
mod texture;

#[cfg(test)]
mod tests;

pub use error::TargetError;
pub use lens::LensMap;
pub use render::{render_target, TargetRenderOptions};
pub use shot::TargetShot;
pub use texture::TargetTexture;
