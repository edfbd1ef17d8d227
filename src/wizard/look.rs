//! The live preview: what the step's camera sees now, before the step measures, so a
//! person can place the target (`p` at a step's first question, again for a fresh
//! frame). On the twin each call renders the step's scene anew with its own noise (the
//! board moves on to the sweep's next view, as a hand would move it).

use super::step::{Preview, StepContext, StepId};
use super::steps_camera::{counts_preview, twin_camera};
use vilcap_twin::sensor::Image;

/// A frame, or why the step has none to show.
pub enum Look {
    Frame(Preview),
    Nothing(&'static str),
}

/// The share of the sensor's capacity the lit targets show at.
const LIT_SHARE: f64 = 0.5;
const LOOK_EXPOSURE_SECS: f64 = 0.01;

pub fn look(step: StepId, ctx: &StepContext, k: usize) -> Result<Look, String> {
    Ok(match step {
        StepId::Intrinsics => Look::Frame(super::steps_camera::look_intrinsics(ctx, k)?),
        StepId::PhotonTransfer | StepId::CameraResponse | StepId::CameraFlatField => Look::Frame(sensor_frame(ctx, step, k, LIT_SHARE, "the lit target now")?),
        StepId::Dark => Look::Frame(sensor_frame(ctx, step, k, 0.0, "the capped lens now")?),
        StepId::Sphere | StepId::ScreenFlatField => Look::Frame(super::steps_rig::look_sphere(ctx, k)?),
        StepId::PlanarScreen => Look::Frame(super::steps_rig::look_planar_screen(ctx, k)?),
        StepId::ProjectorColour => Look::Frame(super::steps_camera::look_projector_colour(ctx, k)?),
        StepId::ColourTransform => Look::Frame(super::steps_colour_chart::look_colour_chart(ctx, k)?),
        StepId::Kinematics => Look::Frame(super::steps_rig::look_kinematics(ctx, k)?),
        StepId::Registration => Look::Nothing("the registration's data come from the scanner, not a camera"),
    })
}

/// The whole sensor under uniform light (`share` of its capacity; 0: capped), in counts
/// from the pedestal (0) to the ADC's end (1).
fn sensor_frame(ctx: &StepContext, step: StepId, k: usize, share: f64, caption: &str) -> Result<Preview, String> {
    let cam = twin_camera(ctx)?;
    let (w, h) = cam.size();
    let t = LOOK_EXPOSURE_SECS.clamp(cam.spec.exposure_min_secs, cam.spec.exposure_max_secs);
    let photons_per_sec = share * cam.capacity_electrons() / (cam.sensor.quantum_efficiency * t);
    let light = Image::filled(w, h, photons_per_sec).map_err(|e| e.to_string())?;
    let seed = vilcap_twin::hash::splitmix64(ctx.step_seed(step) ^ 0x100C ^ k as u64);
    let frame = cam.sensor.expose(&light, t, seed, ctx.threads).map_err(|e| e.to_string())?;
    counts_preview(&cam.sensor, (w, h), &frame.samples, format!("{caption} ({t} s)")).ok_or_else(|| "the sensor's frame is not at the camera's size".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wizard::test_support::{ctx, empty_set, twin};

    /// Each camera step shows a frame of the camera's size (the sphere's around its
    /// disc, the colour step's its screen patch), grey in 0–1, new noise on each look
    /// (the kinematics' board moves on); the scanner's step says it has none.
    #[test]
    fn each_look_is_a_fresh_frame_or_says_why_not() {
        let (rig, set, params) = (twin(), empty_set(), toml::Table::new());
        let c = ctx(&rig, 0, 4, &params, &set);
        let frame = |step, k| match look(step, &c, k).unwrap() {
            Look::Frame(p) => p,
            Look::Nothing(why) => panic!("{}: {why}", step.name()),
        };
        for step in [StepId::Intrinsics, StepId::Dark, StepId::CameraFlatField, StepId::Sphere, StepId::PlanarScreen, StepId::ProjectorColour, StepId::ColourTransform, StepId::Kinematics] {
            let (a, b) = (frame(step, 0), frame(step, 1));
            assert_eq!(a.grey.len(), (a.width_px * a.height_px) as usize, "{}", step.name());
            assert!(a.grey.iter().all(|v| (0.0..=1.0).contains(v)), "{}", step.name());
            assert_ne!(a.grey, b.grey, "{}: a second look is a new frame", step.name());
        }
        assert!(matches!(look(StepId::Registration, &c, 0).unwrap(), Look::Nothing(_)));
    }
}
