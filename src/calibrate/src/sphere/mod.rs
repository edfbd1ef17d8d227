//! Mirrored-sphere ray calibration (the seed's §5.2.2, made exact): the 3-D screen
//! point `s(p)` in `W` of every projector pixel, from a camera that sees a mirrored
//! sphere of known radius reflect small lit blocks of the screen.
//!
//! **What is measured.** A camera of known intrinsics and pose in `W`
//! (`CameraIntrinsics::camera_from_world`) sees the sphere
//! 1. against a backdrop (`fit_sphere_limb`): its outline gives the cone of grazing
//!    rays, hence the centre's direction and — with the radius — its distance;
//! 2. reflecting the projector's blocks: one frame lights every block of the grid
//!    (9 × 9 by default), then `block_frame_bits` frames light the blocks whose index has
//!    that bit set (`decode_blocks`), so each blob is named by its code and not by where
//!    it falls; its centroid is measured with a threshold of its own (`find_blobs`).
//!
//! **From blobs to screen points** (`calibrate_sphere_rays`). Each block's centroid is
//! a camera ray `d`; it meets the sphere at `x` with normal `n` and reflects into the
//! line `x + t (d − 2(d·n)n)`, which meets the screen plane at the block's screen point.
//! The screen plane is an input: on the twin's bench the true plane for the "given"
//! figure and the plane as planar calibration would give it for end to end; the sphere
//! alone from one placement fixes a line per block, not a point, and a joint fit of the
//! plane with the sphere's pose from lines that all start within the sphere's few
//! centimetres is ill-conditioned along the lines (left undone).
//!
//! **The rim rule.** A block whose camera ray meets the sphere at an incidence above
//! `max_incidence_rad` (75° by default) is masked: near the limb the normal turns fast
//! with the image position, so a centroid error of δ px moves the reflected ray by
//! `2δ / (R_px cos θ)` and a radius error ε by about `2ε tanθ`; at 75° both are 3.7 ×
//! their value at the centre, and beyond they grow without bound. The disc share the
//! rule keeps is `sin²(75°) ≈ 93 %` of its area (measured on the segmented disc by
//! `fit_sphere_limb`).
//!
//! **The dense map.** The unmasked blocks' screen points, in the plane's coordinates,
//! are fitted as a function of the projector pixel (`DenseModel`: a homography, exact
//! for a pinhole projector on a plane, optionally with a quadratic correction); blocks
//! off by more than `outlier_factor` × the median residual (and `OUTLIER_FLOOR_M`) are
//! dropped and the fit redone. The map is written at the projector's resolution over
//! the rectangle the used blocks span (plus `extent_margin_px`), NaN outside, and the
//! plane keeps the homography for the rest (an extrapolation; nothing there was
//! measured).

// `!(x > 0.0)` is how these checks refuse NaN along with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod blobs;
mod dense;
mod flat;
mod limb;
mod reflect;

pub use blobs::{block_frame_bits, block_lit_in_frame, decode_blocks, find_blobs, Blob, BlobConfig, DecodedBlock, MonoImage};
pub use dense::DenseModel;
pub use flat::{
    block_signal, fit_screen_flat_field, flat_terms, fresnel_reflectance, sphere_image_px, BlockCoreConfig, BlockSignal, FlatBlock, FlatBlockFit, FlatBlockOutcome, ScreenFlatConfig, ScreenFlatFit, ScreenFlatInput,
    SphereMaterial, MIN_CORE_PIXELS,
};
pub use limb::{fit_sphere_limb, limb_points, LimbConfig, SphereLimbFit};

use crate::error::CalibrateError;
use nalgebra::{Isometry3, Point3, Vector2, Vector3};
use vilcap_scene::calibration::{CameraIntrinsics, Pose, ScreenGeometry, ScreenPlane, SidecarMap, SCREEN_FORMAT_VERSION};

/// The default rim rule: 75° incidence (see the module doc).
pub const DEFAULT_MAX_INCIDENCE_RAD: f64 = 75.0 * std::f64::consts::PI / 180.0;
/// Residuals below this are never outliers (the blobs' own noise on the screen).
pub const SPHERE_OUTLIER_FLOOR_M: f64 = 0.002;

/// The unit camera-frame ray through camera pixel `p` (the lens model undone).
pub(crate) fn ray_camera(k: &CameraIntrinsics, p: [f64; 2]) -> Result<Vector3<f64>, CalibrateError> {
    let n = k.undistort(p, None).map_err(|e| CalibrateError::invalid("image point", e.to_string()))?;
    Ok(Vector3::new(n[0], n[1], 1.0).normalize())
}

/// One block's centroid, named.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockObservation {
    /// The block's centre in projector pixels (pixel centres at integers).
    pub projector_px: [f64; 2],
    /// Its reflection's centroid in camera pixels.
    pub image_px: [f64; 2],
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereRayConfig {
    pub max_incidence_rad: f64,
    pub model: DenseModel,
    pub outlier_factor: f64,
    pub extent_margin_px: f64,
}

impl Default for SphereRayConfig {
    fn default() -> Self {
        SphereRayConfig { max_incidence_rad: DEFAULT_MAX_INCIDENCE_RAD, model: DenseModel::Homography, outlier_factor: 5.0, extent_margin_px: 0.0 }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct SphereRayInput {
    /// The camera's model; its `camera_from_world` places it in `W`.
    pub intrinsics: CameraIntrinsics,
    pub sphere_centre_world_m: Point3<f64>,
    pub sphere_radius_m: f64,
    /// The screen plane: z its normal toward the object.
    pub world_from_plane: Isometry3<f64>,
    pub blocks: Vec<BlockObservation>,
    pub projector_width_px: u32,
    pub projector_height_px: u32,
    pub config: SphereRayConfig,
}

/// What became of one block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BlockOutcome {
    Used,
    /// Beyond the rim rule.
    Masked,
    /// Its ray misses the sphere, or its reflected line the screen plane.
    Missed,
    /// Off the fitted map by more than the outlier cut.
    Outlier,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockRay {
    pub projector_px: [f64; 2],
    pub image_px: [f64; 2],
    pub outcome: BlockOutcome,
    /// Incidence on the sphere (NaN if missed).
    pub incidence_rad: f64,
    /// The reflected line's point on the screen plane (NaN if missed).
    pub screen_point_m: [f64; 3],
    /// Distance from the fitted map (NaN unless used or an outlier).
    pub residual_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SphereRayFit {
    pub geometry: ScreenGeometry,
    pub blocks: Vec<BlockRay>,
    pub blocks_used: usize,
    pub blocks_masked: usize,
    pub blocks_missed: usize,
    pub blocks_dropped: usize,
    /// RMS of the used blocks' residuals.
    pub residual_rms_m: f64,
    /// The projector rectangle the dense map covers: [x0, y0, x1, y1], inclusive.
    pub extent_px: [u32; 4],
}

fn finite3(name: &str, v: &[f64]) -> Result<(), CalibrateError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(CalibrateError::invalid(name, "must be finite"))
    }
}

/// The dense map of screen points from the blocks seen in the sphere (module doc).
pub fn calibrate_sphere_rays(input: &SphereRayInput) -> Result<SphereRayFit, CalibrateError> {
    let c = &input.config;
    if !(input.sphere_radius_m.is_finite() && input.sphere_radius_m > 0.0) {
        return Err(CalibrateError::invalid("sphere_radius_m", format!("{} is not a positive length", input.sphere_radius_m)));
    }
    finite3("sphere_centre_world_m", input.sphere_centre_world_m.coords.as_slice())?;
    finite3("world_from_plane", input.world_from_plane.to_homogeneous().as_slice())?;
    if !(c.max_incidence_rad > 0.0 && c.max_incidence_rad <= std::f64::consts::FRAC_PI_2) {
        return Err(CalibrateError::invalid("max_incidence_rad", format!("{} is not in (0, π/2]", c.max_incidence_rad)));
    }
    if !(c.outlier_factor > 1.0) || !(c.extent_margin_px >= 0.0) {
        return Err(CalibrateError::invalid("config", "outlier_factor must exceed 1 and extent_margin_px be ≥ 0"));
    }
    let (pw, ph) = (input.projector_width_px, input.projector_height_px);
    if pw == 0 || ph == 0 {
        return Err(CalibrateError::invalid("projector size", "must be positive"));
    }
    let world_from_camera = input.intrinsics.camera_from_world().inverse();
    let eye = world_from_camera * Point3::origin();
    let plane_point = input.world_from_plane * Point3::origin();
    let plane_normal = input.world_from_plane * Vector3::z();
    let mut blocks = Vec::with_capacity(input.blocks.len());
    for (i, b) in input.blocks.iter().enumerate() {
        finite3(&format!("blocks[{i}]"), &[b.projector_px[0], b.projector_px[1], b.image_px[0], b.image_px[1]])?;
        if !(b.projector_px[0] >= -0.5 && b.projector_px[1] >= -0.5 && b.projector_px[0] <= f64::from(pw) - 0.5 && b.projector_px[1] <= f64::from(ph) - 0.5) {
            return Err(CalibrateError::invalid(format!("blocks[{i}].projector_px"), format!("{:?} is outside the {pw} × {ph} projector", b.projector_px)));
        }
        let d = world_from_camera * ray_camera(&input.intrinsics, b.image_px)?;
        let mut ray = BlockRay { projector_px: b.projector_px, image_px: b.image_px, outcome: BlockOutcome::Missed, incidence_rad: f64::NAN, screen_point_m: [f64::NAN; 3], residual_m: f64::NAN };
        if let Some((x, n)) = reflect::hit_sphere(&eye, &d, &input.sphere_centre_world_m, input.sphere_radius_m) {
            ray.incidence_rad = (-d.dot(&n)).clamp(-1.0, 1.0).acos();
            if ray.incidence_rad > c.max_incidence_rad {
                ray.outcome = BlockOutcome::Masked;
            } else if let Some(s) = reflect::hit_plane(&x, &reflect::reflect(&d, &n), &plane_point, &plane_normal) {
                ray.outcome = BlockOutcome::Used;
                ray.screen_point_m = [s.x, s.y, s.z];
            }
        }
        blocks.push(ray);
    }
    let plane_from_world = input.world_from_plane.inverse();
    let on_plane = |s: &[f64; 3]| {
        let q = plane_from_world * Point3::from(*s);
        Vector2::new(q.x, q.y)
    };
    let fit_used = |blocks: &[BlockRay]| {
        let used: Vec<&BlockRay> = blocks.iter().filter(|b| b.outcome == BlockOutcome::Used).collect();
        let src: Vec<Vector2<f64>> = used.iter().map(|b| Vector2::from(b.projector_px)).collect();
        let dst: Vec<Vector2<f64>> = used.iter().map(|b| on_plane(&b.screen_point_m)).collect();
        dense::fit_dense(&src, &dst, c.model)
    };
    let residual = |fit: &dense::DenseFit, b: &BlockRay| fit.map(&Vector2::from(b.projector_px)).map_or(f64::INFINITY, |m| (m - on_plane(&b.screen_point_m)).norm());
    let mut fit = fit_used(&blocks)?;
    let mut res: Vec<f64> = blocks.iter().filter(|b| b.outcome == BlockOutcome::Used).map(|b| residual(&fit, b)).collect();
    res.sort_by(f64::total_cmp);
    let cut = (c.outlier_factor * res[res.len() / 2]).max(SPHERE_OUTLIER_FLOOR_M);
    let mut dropped = 0;
    for b in blocks.iter_mut().filter(|b| b.outcome == BlockOutcome::Used) {
        if residual(&fit, b) > cut {
            b.outcome = BlockOutcome::Outlier;
            dropped += 1;
        }
    }
    if dropped > 0 {
        fit = fit_used(&blocks)?;
    }
    for b in blocks.iter_mut().filter(|b| matches!(b.outcome, BlockOutcome::Used | BlockOutcome::Outlier)) {
        b.residual_m = residual(&fit, b);
    }
    let used: Vec<&BlockRay> = blocks.iter().filter(|b| b.outcome == BlockOutcome::Used).collect();
    let residual_rms_m = (used.iter().map(|b| b.residual_m * b.residual_m).sum::<f64>() / used.len() as f64).sqrt();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for b in &used {
        (x0, y0, x1, y1) = (x0.min(b.projector_px[0]), y0.min(b.projector_px[1]), x1.max(b.projector_px[0]), y1.max(b.projector_px[1]));
    }
    let m = c.extent_margin_px;
    let extent_px = [
        (x0 - m).ceil().clamp(0.0, f64::from(pw - 1)) as u32,
        (y0 - m).ceil().clamp(0.0, f64::from(ph - 1)) as u32,
        (x1 + m).floor().clamp(0.0, f64::from(pw - 1)) as u32,
        (y1 + m).floor().clamp(0.0, f64::from(ph - 1)) as u32,
    ];
    let n = pw as usize * ph as usize;
    let mut ch = [vec![f32::NAN; n], vec![f32::NAN; n], vec![f32::NAN; n]];
    for y in extent_px[1]..=extent_px[3] {
        for x in extent_px[0]..=extent_px[2] {
            if let Some(q) = fit.map(&Vector2::new(f64::from(x), f64::from(y))) {
                let s = input.world_from_plane * Point3::new(q.x, q.y, 0.0);
                let i = y as usize * pw as usize + x as usize;
                for k in 0..3 {
                    ch[k][i] = s[k] as f32;
                }
            }
        }
    }
    let [cx, cy, cz] = ch;
    let h = fit.h;
    let geometry = ScreenGeometry {
        format_version: SCREEN_FORMAT_VERSION,
        projector_width_px: pw,
        projector_height_px: ph,
        planes: vec![ScreenPlane { world_from_plane: Pose::from_isometry(&input.world_from_plane), plane_m_from_projector_px: Some([[h[(0, 0)], h[(0, 1)], h[(0, 2)]], [h[(1, 0)], h[(1, 1)], h[(1, 2)]], [h[(2, 0)], h[(2, 1)], h[(2, 2)]]]) }],
        fold: None,
        dense_map: Some(SidecarMap::new(pw, ph, vec![("X".into(), cx), ("Y".into(), cy), ("Z".into(), cz)])),
    };
    let count = |o: BlockOutcome| blocks.iter().filter(|b| b.outcome == o).count();
    Ok(SphereRayFit {
        geometry,
        blocks_used: count(BlockOutcome::Used),
        blocks_masked: count(BlockOutcome::Masked),
        blocks_missed: count(BlockOutcome::Missed),
        blocks_dropped: dropped,
        blocks,
        residual_rms_m,
        extent_px,
    })
}
