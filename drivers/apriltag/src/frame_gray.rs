//! A camera frame (16-bit samples of some bit depth, a pedestal) as the 8-bit grey image
//! the detector reads: a linear map, so edges stay where the light put them.
//!
//! Per colour site (one for mono; the four sites of an RGGB mosaic; the three channels
//! of RGB, averaged after), `grey = (sample − pedestal) · 250 / (p − pedestal)`, rounded
//! and clipped to 0..=255, where `p` is the site's 99.9th percentile: the image's white
//! lands near 250 whatever the exposure, and only the brightest 0.1 % clip. Scaling each
//! Bayer site on its own balances the mosaic on a neutral (black and white) board.

use crate::error::AprilTagError;
use crate::gray::GrayImage;
use vilcap_api::{Frame, PixelFormat};

/// The percentile mapped to [`WHITE_GREY`].
pub const WHITE_PERCENTILE: f64 = 0.999;
pub const WHITE_GREY: f64 = 250.0;

pub fn frame_to_gray(frame: &Frame) -> Result<GrayImage, AprilTagError> {
    let m = &frame.meta;
    let bad = |reason: String| Err(AprilTagError::InvalidFrame { reason });
    let channels = m.pixel_format.channels();
    let n = (m.width as usize).checked_mul(m.height as usize).ok_or(AprilTagError::ImageTooLarge { width: m.width, height: m.height })?;
    if n == 0 || frame.samples.len() != n * channels {
        return bad(format!("{}x{} {} needs {} samples, found {}", m.width, m.height, m.pixel_format.name(), n * channels, frame.samples.len()));
    }
    if !(1..=m.pixel_format.container_bits()).contains(&m.bit_depth) {
        return bad(format!("bit depth {} does not fit {}", m.bit_depth, m.pixel_format.name()));
    }
    if !(m.pedestal_counts.is_finite() && m.pedestal_counts >= 0.0) {
        return bad(format!("pedestal {} counts", m.pedestal_counts));
    }
    let w = m.width as usize;
    // The colour site of sample k (pixel index k / channels).
    let site: Box<dyn Fn(usize) -> usize> = match m.pixel_format {
        PixelFormat::Mono8 | PixelFormat::Mono16 => Box::new(|_| 0),
        PixelFormat::BayerRggb16 => Box::new(move |k| ((k / w) % 2) * 2 + (k % w) % 2),
        PixelFormat::Rgb16 => Box::new(|k| k % 3),
    };
    let sites = match m.pixel_format {
        PixelFormat::BayerRggb16 => 4,
        PixelFormat::Rgb16 => 3,
        _ => 1,
    };
    let top = frame.saturation_counts() as usize;
    let mut histograms = vec![vec![0u32; top + 1]; sites];
    for (k, s) in frame.samples.iter().enumerate() {
        histograms[site(k)][(*s as usize).min(top)] += 1;
    }
    let scale: Vec<f64> = histograms
        .iter()
        .map(|h| {
            let white = percentile(h, WHITE_PERCENTILE) as f64;
            if white > m.pedestal_counts + 1.0 {
                WHITE_GREY / (white - m.pedestal_counts)
            } else {
                1.0
            }
        })
        .collect();
    let grey = |k: usize| ((frame.samples[k] as f64).min(top as f64) - m.pedestal_counts) * scale[site(k)];
    let pixels = (0..n)
        .map(|i| {
            let v = if channels == 1 { grey(i) } else { (0..channels).map(|c| grey(i * channels + c)).sum::<f64>() / channels as f64 };
            v.round().clamp(0.0, 255.0) as u8
        })
        .collect();
    Ok(GrayImage { width: m.width, height: m.height, pixels })
}

/// The smallest value at or above fraction `q` of the counts.
fn percentile(histogram: &[u32], q: f64) -> usize {
    let total: u64 = histogram.iter().map(|c| u64::from(*c)).sum();
    let want = (q * total as f64).ceil() as u64;
    let mut seen = 0u64;
    for (v, c) in histogram.iter().enumerate() {
        seen += u64::from(*c);
        if seen >= want.max(1) {
            return v;
        }
    }
    histogram.len().saturating_sub(1)
}
