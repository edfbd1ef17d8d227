//! A complete calibration with awkward numbers (not representable in short decimals,
//! subnormal, negative zero) so a lossy float round trip would show.

use crate::calibration::*;
use std::collections::BTreeMap;

pub fn provenance() -> Provenance {
    Provenance {
        created_utc: "2025-03-01T12:00:00Z".into(),
        software_version: "vilcap 0.1.0".into(),
        source: CalibrationSource::TwinTruth,
        inputs: vec!["runs/2025-03-01/flat".into()],
        residuals: BTreeMap::from([("reprojection_rms_px".to_string(), 0.1 + 0.2), ("plane_fit_rms_m".to_string(), 1.0 / 3.0)]),
    }
}

pub fn pose(t: [f64; 3]) -> Pose {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    Pose { rotation_wxyz: [h, 0.0, h, -0.0], translation_m: t }
}

pub fn response_table(gamma: f64) -> Vec<f64> {
    (0..256).map(|k| 0.002 + (k as f64 / 255.0).powf(gamma)).collect()
}

pub fn projector_response() -> ProjectorResponse {
    ProjectorResponse { format_version: 1, red_rel: response_table(2.2), green_rel: response_table(2.1), blue_rel: response_table(2.3) }
}

pub fn ramp(n: usize, scale: f32) -> Vec<f32> {
    (0..n).map(|i| 0.5 + scale * i as f32 / 7.0).collect()
}

pub fn camera(name: &str, with_maps: bool) -> CameraCalibration {
    let (w, h) = (4u32, 3u32);
    CameraCalibration {
        name: name.into(),
        intrinsics: Some(CameraIntrinsics {
            format_version: 1,
            image_width_px: w,
            image_height_px: h,
            fx_px: 1234.5678901234567,
            fy_px: 1234.0 + 1e-9,
            cx_px: 1.5,
            cy_px: 0.9999999999999999,
            distortion_model: DistortionModel::RationalPolynomial,
            distortion_coefficients: vec![-0.1, 0.01, 1e-300, -0.0, 5e-324, 0.3, 0.2, 0.1],
            camera_from_world: pose([0.1, -0.2, 1.0 / 7.0]),
        }),
        response: Some(CameraResponse { format_version: 1, model: ResponseModel::Table, linear_counts: vec![0.0, 100.0, 4095.0], response_counts: vec![0.0, 150.5, 4095.0] }),
        dark: Some(DarkModel { format_version: 1, bias_counts: 1.25, dark_current_counts_per_sec: 0.75, measured_exposures_secs: vec![0.01, 0.1], measured_dark_counts: vec![1.3, 1.4] }),
        photon_transfer: Some(PhotonTransfer { format_version: 1, electrons_per_count: 0.61, read_noise_electrons: 2.4, full_well_electrons: 10500.0 }),
        flat_field: with_maps.then(|| FlatField::new(w, h, ramp(12, 0.1))),
        mixing: Some(Mixing { format_version: 1, camera_from_projector: [[1.0, 0.1, 0.01], [0.2, 0.9, 0.1], [0.0, 0.15, 1.1]] }),
        black_level: Some(if with_maps {
            BlackLevel {
                format_version: 1,
                uniform_counts_per_sec_rgb: None,
                map: Some(SidecarMap::new(8, 6, vec![("R".into(), ramp(48, 0.01)), ("G".into(), ramp(48, 0.02)), ("B".into(), ramp(48, 0.03))])),
            }
        } else {
            BlackLevel { format_version: 1, uniform_counts_per_sec_rgb: Some([0.01, 0.02, 0.03]), map: None }
        }),
        colour: Some(ColourTransform { format_version: 1, camera_from_probe: [[0.9, 0.05, 0.05], [0.1, 0.8, 0.1], [0.0, 0.1, 0.9]] }),
    }
}

pub fn screen() -> ScreenGeometry {
    let (w, h) = (8u32, 6u32);
    let mut xyz = [vec![], vec![], vec![]];
    for y in 0..h {
        for x in 0..w {
            let miss = x == 7 && y == 5;
            xyz[0].push(if miss { f32::NAN } else { x as f32 * 0.01 });
            xyz[1].push(if miss { f32::NAN } else { y as f32 * 0.01 });
            xyz[2].push(if miss { f32::NAN } else { 1.0 });
        }
    }
    let [x, y, z] = xyz;
    let hom = [[0.001, 0.0, -0.4], [0.0, 0.001, -0.3], [0.0, 0.0, 1.0]];
    ScreenGeometry {
        format_version: 1,
        projector_width_px: w,
        projector_height_px: h,
        planes: vec![
            ScreenPlane { world_from_plane: Pose::IDENTITY, plane_m_from_projector_px: Some(hom) },
            ScreenPlane { world_from_plane: pose([0.5, 0.0, 0.5]), plane_m_from_projector_px: Some(hom) },
        ],
        fold: Some(Fold { line_abc_projector_px: [1.0, 0.0, -3.5] }),
        dense_map: Some(SidecarMap::new(w, h, vec![("X".into(), x), ("Y".into(), y), ("Z".into(), z)])),
    }
}

pub fn full_set() -> CalibrationSet {
    let mut set = CalibrationSet::new("sim", provenance());
    set.kind = Some("twin".into());
    set.projector_response = Some(projector_response());
    set.screen = Some(screen());
    set.screen_flat_field = Some(FlatField::new(8, 6, ramp(48, -0.05)));
    set.region_scales = Some(RegionScales { format_version: 1, scales_counts_per_sec: vec![120.5, 80.25, 1e-3] });
    let mut k = PanTiltKinematics::ideal();
    k.pan_axis_point_world_m = [0.01, -0.02, 0.0];
    k.tilt_encoder_offset_rad = 0.001;
    set.pan_tilt = Some(k);
    set.mesh_registration = Some(MeshRegistration { format_version: 1, board_from_mesh: pose([0.0, 0.0, 0.05]), rms_error_m: 2.5e-4, mesh_sha256: None });
    set.cameras = vec![camera("cam0", true), camera("cam1", false)];
    set
}
