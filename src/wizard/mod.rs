//! The calibration wizard (`vilcap calibrate`): the calibration steps in order, each
//! explained, run, shown (a preview of what the camera saw) and checked on the spot, with
//! a redo offered; then one calibration set saved under the calibration root with its
//! provenance, and the rig file pointed at its hash. Interactive on a terminal, or
//! driven by a steps file.

pub mod look;
pub mod preview;
pub mod save;
pub mod session;
pub mod step;
pub mod steps_camera;
pub mod steps_colour_chart;
pub mod steps_file;
pub mod steps_response;
pub mod steps_rig;
pub mod steps_screen_flat;
pub mod targets;
#[cfg(test)]
mod test_support;

pub use step::{camera_entry, Preview, StepContext, StepId, StepOutcome, ALL_STEPS};

pub use session::{default_work_dir, Wizard, WizardConfig, WizardEnd};
pub use steps_file::StepsFile;

#[derive(Debug, thiserror::Error)]
pub enum WizardError {
    #[error("step `{step}`: {reason}")]
    Step { step: &'static str, reason: String },
    #[error("step `{step}`: its checks failed on all {attempts} attempts: {}", failed.join("; "))]
    StepFailed { step: &'static str, attempts: u32, failed: Vec<String> },
    #[error("cannot save: {0}")]
    Save(String),
    #[error("terminal: {0}")]
    Terminal(std::io::Error),
}

/// Run one step.
pub fn run_step(id: StepId, ctx: &StepContext) -> Result<StepOutcome, String> {
    match id {
        StepId::Intrinsics => steps_camera::intrinsics(ctx),
        StepId::CameraResponse => steps_response::camera_response(ctx),
        StepId::PhotonTransfer => steps_camera::photon_transfer(ctx),
        StepId::Dark => steps_camera::dark(ctx),
        StepId::CameraFlatField => steps_camera::camera_flat_field(ctx),
        StepId::ProjectorColour => steps_camera::projector_colour(ctx),
        StepId::ColourTransform => steps_colour_chart::colour_transform(ctx),
        StepId::PlanarScreen => steps_rig::planar_screen(ctx),
        StepId::Sphere => steps_rig::sphere(ctx),
        StepId::ScreenFlatField => steps_screen_flat::screen_flat_field(ctx),
        StepId::Kinematics => steps_rig::kinematics(ctx),
        StepId::Registration => steps_rig::registration(ctx),
    }
}
