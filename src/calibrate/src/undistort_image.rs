//! Images undistorted through OpenCV (Debian's, whose `initUndistortRectifyMap` is in
//! calib3d): `initUndistortRectifyMap` gives, for every pixel
//! of the pinhole image with the same camera matrix, where it lies in the distorted
//! image (the lens's forward model, so no inverse polynomial is fitted), and `remap`
//! samples there bilinearly. A pixel whose source falls outside the image, or touches an
//! invalid pixel (saturated, masked), is invalid in the result — nothing is invented.

use crate::error::CalibrateError;
use opencv::core::{Mat, Scalar, Size, CV_32FC1};
use opencv::prelude::*;
use vilcap_scene::calibration::CameraIntrinsics;

/// Where each pixel of the undistorted image comes from in the distorted one.
#[derive(Debug, Clone, PartialEq)]
pub struct UndistortMap {
    pub width_px: u32,
    pub height_px: u32,
    /// Source x and y per output pixel, row-major (pixel centres at integers).
    pub source_x_px: Vec<f32>,
    pub source_y_px: Vec<f32>,
}

fn mat_values(m: &Mat, what: &'static str) -> Result<Vec<f32>, CalibrateError> {
    let m = if m.is_continuous() { m.clone() } else { m.try_clone().map_err(CalibrateError::opencv(what))? };
    Ok(m.data_typed::<f32>().map_err(CalibrateError::opencv(what))?.to_vec())
}

/// The map of `intrinsics`'s lens (plumb-bob or rational), keeping its camera matrix.
pub fn undistort_map(intrinsics: &CameraIntrinsics) -> Result<UndistortMap, CalibrateError> {
    let k = [intrinsics.fx_px, 0.0, intrinsics.cx_px, 0.0, intrinsics.fy_px, intrinsics.cy_px, 0.0, 0.0, 1.0];
    let km = Mat::new_rows_cols_with_data(3, 3, &k).map_err(CalibrateError::opencv("camera matrix"))?;
    let d = &intrinsics.distortion_coefficients;
    let dm = Mat::new_rows_cols_with_data(1, d.len() as i32, d).map_err(CalibrateError::opencv("distortion coefficients"))?;
    let (w, h) = (intrinsics.image_width_px as i32, intrinsics.image_height_px as i32);
    let (mut map_x, mut map_y) = (Mat::default(), Mat::default());
    opencv::calib3d::init_undistort_rectify_map(&km, &dm, &Mat::default(), &km, Size::new(w, h), CV_32FC1, &mut map_x, &mut map_y)
        .map_err(CalibrateError::opencv("initUndistortRectifyMap"))?;
    Ok(UndistortMap {
        width_px: intrinsics.image_width_px,
        height_px: intrinsics.image_height_px,
        source_x_px: mat_values(&map_x, "map x")?,
        source_y_px: mat_values(&map_y, "map y")?,
    })
}

/// An undistorted image and which of its pixels are measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct UndistortedImage {
    pub values: Vec<f32>,
    pub valid: Vec<bool>,
}

/// `values` (one channel, row-major, the map's size) undistorted; `valid` marks the
/// source's good pixels (all good when `None`).
pub fn undistort_image(map: &UndistortMap, values: &[f32], valid: Option<&[bool]>) -> Result<UndistortedImage, CalibrateError> {
    let (w, h) = (map.width_px as usize, map.height_px as usize);
    let n = w * h;
    if values.len() != n || valid.is_some_and(|v| v.len() != n) {
        return Err(CalibrateError::invalid("image", format!("{} values ({} validity flags) for a {w} × {h} map", values.len(), valid.map_or(n, |v| v.len()))));
    }
    let src = Mat::new_rows_cols_with_data(h as i32, w as i32, values).map_err(CalibrateError::opencv("image"))?;
    let mx = Mat::new_rows_cols_with_data(h as i32, w as i32, &map.source_x_px).map_err(CalibrateError::opencv("map x"))?;
    let my = Mat::new_rows_cols_with_data(h as i32, w as i32, &map.source_y_px).map_err(CalibrateError::opencv("map y"))?;
    let mut dst = Mat::default();
    opencv::imgproc::remap(&src, &mut dst, &mx, &my, opencv::imgproc::INTER_LINEAR, opencv::core::BORDER_CONSTANT, Scalar::all(0.0))
        .map_err(CalibrateError::opencv("remap"))?;
    let out = mat_values(&dst, "remapped image")?;
    // Valid where all four bilinear taps are inside and good.
    let good = |x: i64, y: i64| x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && valid.is_none_or(|v| v[y as usize * w + x as usize]);
    let mask = (0..n)
        .map(|i| {
            let (x, y) = (map.source_x_px[i] as f64, map.source_y_px[i] as f64);
            if !(x.is_finite() && y.is_finite()) {
                return false;
            }
            let (x0, y0) = (x.floor() as i64, y.floor() as i64);
            good(x0, y0) && good(x0 + 1, y0) && good(x0, y0 + 1) && good(x0 + 1, y0 + 1)
        })
        .collect::<Vec<bool>>();
    let values = out.iter().zip(&mask).map(|(v, ok)| if *ok { *v } else { 0.0 }).collect();
    Ok(UndistortedImage { values, valid: mask })
}
