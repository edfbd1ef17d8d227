//! What a twin camera needs from the world: where the board is at a clock time, and a
//! renderer that turns a pose and a screen's content into radiance per pixel.

use nalgebra::Isometry3;
use std::sync::Arc;
use vilcap_api::{ClockTime, ProjectorFrame};

use crate::sensor::Image;

/// The board's true pose in the rig frame at a clock time: the pan/tilt's physical axis
/// angles (backlash and encoder steps included, as its simulator has them) through the
/// true kinematics, plus any vibration the world models.
pub trait BoardPoseSource: Send + Sync {
    fn world_from_board_at(&self, t: ClockTime) -> Isometry3<f64>;
}

/// A board that never moves (tests, and renders of a single pose).
pub struct FixedPose(pub Isometry3<f64>);

impl BoardPoseSource for FixedPose {
    fn world_from_board_at(&self, _t: ClockTime) -> Isometry3<f64> {
        self.0
    }
}

/// One render: which camera (index into the rig's cameras), the board's pose, and what
/// the screen shows (`None`: the projector is blank, which still emits its black light).
pub struct RenderRequest<'a> {
    pub camera_index: usize,
    pub world_from_board: &'a Isometry3<f64>,
    pub screen: Option<&'a ProjectorFrame>,
    /// Whether the projector shows the frame's code on its code cells (a shown frame
    /// always does; off renders the same frame with those cells dark, to measure what
    /// the code's light changes). Nothing to a renderer whose rig shows no code.
    pub code_light: bool,
}

/// Radiance per camera pixel (linear camera RGB, in the units the rig's
/// `white_signal_electrons_per_sec` is stated for: 1 = the signal of a white Lambertian
/// object under a full-white screen), full sensor size, row 0 at the top.
pub trait SceneRenderer: Send + Sync {
    fn render(&self, request: &RenderRequest<'_>) -> Result<Image<[f64; 3]>, String>;
}

impl<T: SceneRenderer + ?Sized> SceneRenderer for Arc<T> {
    fn render(&self, request: &RenderRequest<'_>) -> Result<Image<[f64; 3]>, String> {
        (**self).render(request)
    }
}
