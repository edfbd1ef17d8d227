//! The calibration suite: measure, from the rig's own captures, the numbers the capture
//! pipeline otherwise has to be told (`vilcap_scene::calibration`). Each calibration is a
//! library function over plain measurements (corners, pair statistics), so the same code
//! runs on a real camera's frames and on the twin's, where the answer is known and the
//! bench (`vilcap bench calibration`) judges it.
//!
//! - [`calibrate_intrinsics`]: camera matrix and plumb-bob distortion from AprilTag board
//!   views (OpenCV `calibrateCamera`), with per-view residuals and the image area the
//!   corners covered ([`CoveredArea`]) — a lens model is only known where it was seen.
//! - [`projection_error`]: how far an estimated model projects the true rays, over an
//!   area (the twin's figure of merit, needing the truth), as it stands or
//!   [up to a rotation](projection_error_up_to_rotation) of the camera frame.
//! - [`photon_transfer`]: conversion gain K (electrons per count) and read noise from
//!   pairs of flat fields (EMVA 1288's photon-transfer method), [`pair_stats`] reducing
//!   each pair.
//! - [`fit_camera_response`]: the camera response `f` from an exposure sweep of a steady
//!   scene (`Identity` when the means lie on a line, a table otherwise), clipped frames
//!   left out ([`response_sample`] reducing each frame).
//! - [`fit_dark`]: bias and dark current from capped frames at several exposures
//!   ([`dark_level`] reducing each), the measured means kept.
//! - [`fit_projector_colour`]: the projector's per-primary response `g` (a monotone
//!   256-entry table that keeps the knee), the mixing `M` and the black light from
//!   uniform patches measured in camera RGB, with the seed's quadratic beside it;
//!   [`fit_camera_from_probe`] for `C`, from a colour chart on a tag mount through
//!   [`measure_chart`] and [`fit_chart`]; [`drives_for_camera_light`], the compositor's
//!   `g⁻¹ M⁻¹`, to check that requests come back.
//! - [`fit_camera_flat_field`]: the camera's flat field `V(u)`, pixel by pixel, from
//!   frames of a uniformly lit target and capped frames, with its own noise.
//! - [`undistort_map`] / [`undistort_image`]: images undistorted through OpenCV
//!   (`initUndistortRectifyMap`, `remap`), pixels without a good source marked invalid.
//! - [`register_marked_points`] / [`register_scan`]: the object's mesh in the board
//!   frame from marked points (Kabsch) or a scan of the board (point-to-plane ICP).
//! - [`calibrate_sphere_rays`]: the dense map of screen points `s(p)` from a mirrored
//!   sphere of known radius (the seed's §5.2.2): blobs of lit blocks with their own
//!   thresholds ([`find_blobs`]), named by a binary code over frames ([`decode_blocks`]),
//!   the sphere's pose from its outline ([`fit_sphere_limb`]), reflected lines met with
//!   the screen plane, a smooth map, the rim masked past 75° incidence.
//! - [`fit_screen_flat_field`]: the screen's flat field `G(p)` through the same sphere:
//!   each block's image core ([`block_signal`]: a mirror conserves radiance; under
//!   3 × 3 px it is left out) divided by the sphere's Fresnel reflectance at its
//!   incidence ([`SphereMaterial`]), `log G` a smooth polynomial over the projector;
//!   [`sphere_image_px`] says where a screen point's reflection will be seen.
//! - [`read_opencv_yaml`] / [`write_opencv_yaml`], [`read_ros_yaml`] / [`write_ros_yaml`]:
//!   camera intrinsics as OpenCV FileStorage YAML (through OpenCV) and ROS `camera_info`
//!   YAML, accepting only the keys those tools write.
//! - [`calibrate_kinematics`]: the pan/tilt unit's axes (lines, non-orthogonality), the
//!   board's pose at encoder zero, from encoder readings and tracked board poses
//!   (Levenberg–Marquardt, gauge fixed explicitly), with [`with_encoder_offsets`] and
//!   [`reframe_kinematics`] to re-express the result for another zero or frame.
//! - [`calibrate_planar_screen`]: the screen's planes and one homography projector px →
//!   plane metres per plane (the fold of a corner screen found) from one camera position
//!   that sees the tracking board, a printed sheet on each plane and projected fiducials
//!   (the seed's §5.2.1 without its hand-measured projected size).

mod colour;
mod coverage;
mod cv;
mod dark;
mod error;
mod flat;
mod intrinsics;
mod intrinsics_yaml;
mod kinematics;
mod photon;
mod projection;
mod registration;
mod response;
mod undistort_image;
mod screen;
mod sphere;

pub use colour::{
    unit_green_matrix_error, fit_chart, measure_chart, srgb8_to_linear, ChartFit, ChartImages, ChartMeasurement, ColourChart, PatchReading,
    drives_for_camera_light, fit_camera_from_probe, fit_projector_colour, primaries_from_camera, ColourDrives, ColourFit, ColourResiduals, ColourSweep,
    PatchMeasurement, ProbeTransformFit, SeedQuadratic, MIN_RAMP_SAMPLES, RESIDUAL_FLOOR_REL,
};
pub use coverage::CoveredArea;
pub use dark::{dark_level, fit_dark, DarkLevel};
pub use error::CalibrateError;
pub use flat::{fit_camera_flat_field, FlatFieldFit, FlatFrames, MIN_LIT_FRAMES};
pub use intrinsics::{calibrate_intrinsics, ImageSize, IntrinsicsFit, IntrinsicsStdDev, LensModel, MIN_CORNERS_PER_VIEW, MIN_VIEWS};
pub use intrinsics_yaml::{read_opencv_yaml, read_ros_yaml, write_opencv_yaml, write_ros_yaml, OPENCV_CALIBRATION_KEYS};
pub use kinematics::{
    calibrate_kinematics, canonical_kinematics, pose_residual, reframe_kinematics, with_encoder_offsets, KinematicsConfig, KinematicsFit, KinematicsObservation, PoseResidual, PoseSigma, MIN_KINEMATICS_POSES,
};
pub use photon::{pair_stats, photon_transfer, PairStats, PhotonTransferConfig, PhotonTransferFit, MIN_LINEAR_LEVELS};
pub use undistort_image::{undistort_image, undistort_map, UndistortMap, UndistortedImage};
pub use response::{fit_camera_response, response_sample, ResponseFit, ResponseSample, MIN_RESPONSE_SAMPLES, RESPONSE_FLOOR_COUNTS};
pub use registration::{register_marked_points, register_scan, RegistrationFit, ScanConfig, MIN_MARKED_POINTS};
pub use projection::{projection_error, projection_error_up_to_rotation, ProjectionError};
pub use sphere::{
    block_frame_bits, block_lit_in_frame, calibrate_sphere_rays, decode_blocks, find_blobs, fit_sphere_limb, limb_points, Blob, BlobConfig, BlockObservation, BlockOutcome, BlockRay, DecodedBlock, DenseModel,
    LimbConfig, MonoImage, SphereLimbFit, SphereRayConfig, SphereRayFit, SphereRayInput, DEFAULT_MAX_INCIDENCE_RAD, SPHERE_OUTLIER_FLOOR_M,
};
pub use sphere::{
    block_signal, fit_screen_flat_field, flat_terms, fresnel_reflectance, sphere_image_px, BlockCoreConfig, BlockSignal, FlatBlock, FlatBlockFit, FlatBlockOutcome, ScreenFlatConfig, ScreenFlatFit, ScreenFlatInput,
    SphereMaterial, MIN_CORE_PIXELS,
};
pub use screen::{calibrate_planar_screen, PlanarScreenFit, PlanarScreenInput, PlaneResidual, ProjectedPoint, MIN_FOLD_ANGLE_RAD, MIN_SCREEN_POINTS_PER_PLANE, OUTLIER_FACTOR, OUTLIER_FLOOR_M};

#[cfg(test)]
mod tests;
