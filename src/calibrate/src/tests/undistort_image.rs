use crate::{undistort_image, undistort_map};
use vilcap_scene::calibration::{CameraIntrinsics, DistortionModel, Pose, INTRINSICS_FORMAT_VERSION};

fn lens() -> CameraIntrinsics {
    CameraIntrinsics {
        format_version: INTRINSICS_FORMAT_VERSION,
        image_width_px: 320,
        image_height_px: 240,
        fx_px: 300.0,
        fy_px: 301.0,
        cx_px: 161.3,
        cy_px: 118.7,
        distortion_model: DistortionModel::PlumbBob,
        distortion_coefficients: vec![-0.25, 0.08, 1e-3, -5e-4, 0.0],
        camera_from_world: Pose::IDENTITY,
    }
}

/// A smooth scene on the normalised image plane.
fn scene(n: [f64; 2]) -> f64 {
    1.0 + 0.5 * (3.0 * n[0]).sin() * (2.0 * n[1]).cos() + 0.3 * n[0] * n[1]
}

#[test]
fn an_image_through_the_lens_comes_back_as_the_pinhole_sees_it() {
    let k = lens();
    let (w, h) = (k.image_width_px as usize, k.image_height_px as usize);
    // The distorted image: each pixel shows the scene at the ray the lens maps onto it.
    let distorted: Vec<f32> = (0..w * h).map(|i| scene(k.undistort([(i % w) as f64, (i / w) as f64], None).unwrap()) as f32).collect();
    let map = undistort_map(&k).unwrap();
    let out = undistort_image(&map, &distorted, None).unwrap();
    let (mut worst, mut valid) = (0.0f64, 0);
    for i in 0..w * h {
        if !out.valid[i] {
            continue;
        }
        valid += 1;
        let n = [((i % w) as f64 - k.cx_px) / k.fx_px, ((i / w) as f64 - k.cy_px) / k.fy_px];
        worst = worst.max((out.values[i] as f64 - scene(n)).abs());
    }
    // Bilinear interpolation of a scene this smooth: well under 1 % of its range.
    assert!(worst < 3e-3, "worst difference {worst}");
    // Barrel distortion pulls the image in: every pinhole pixel has a source.
    assert_eq!(valid, w * h);
    // A pincushion pushes it out: the pinhole's corners have none.
    let pincushion = CameraIntrinsics { distortion_coefficients: vec![0.25, 0.0, 0.0, 0.0, 0.0], ..lens() };
    let out_p = undistort_image(&undistort_map(&pincushion).unwrap(), &distorted, None).unwrap();
    let valid_p = out_p.valid.iter().filter(|v| **v).count();
    assert!(!out_p.valid[0] && !out_p.valid[w * h - 1] && valid_p > w * h / 2 && valid_p < w * h, "{valid_p} of {} valid", w * h);

    // An invalid source pixel spoils exactly the outputs that sample it.
    let mut mask = vec![true; w * h];
    let centre = 120 * w + 160;
    mask[centre] = false;
    let masked = undistort_image(&map, &distorted, Some(&mask)).unwrap();
    let spoiled = masked.valid.iter().zip(&out.valid).filter(|(a, b)| **b && !**a).count();
    assert!((1..=9).contains(&spoiled), "{spoiled} outputs lost to one bad pixel");
    assert!(undistort_image(&map, &distorted[1..], None).is_err());
}
