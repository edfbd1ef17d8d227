//! Image helpers shared by the tests.

use vilcap_apriltag::{Board, GrayImage};

/// The board the detection tests use: 3 rows x 4 cols, ids 0..12, 40 mm tags, gaps of
/// two cells (10 mm).
pub fn board_3x4() -> Board {
    Board {
        rows: 3,
        cols: 4,
        tag_size_m: 0.04,
        tag_spacing_m: 0.01,
        first_id: 0,
    }
}

/// Nearest-neighbour resampling by `factor`: output pixel centre `(i + 0.5)` samples
/// the input pixel containing `(i + 0.5) / factor`, so the crate's pixel convention
/// maps a point p to `p * factor`.
pub fn scale_nearest(img: &GrayImage, factor: f64) -> GrayImage {
    let w = (f64::from(img.width) * factor).round() as u32;
    let h = (f64::from(img.height) * factor).round() as u32;
    let src = |i: u32, n: u32| (((f64::from(i) + 0.5) / factor) as u32).min(n - 1);
    let mut pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            pixels.push(img.get(src(x, img.width), src(y, img.height)).unwrap());
        }
    }
    GrayImage {
        width: w,
        height: h,
        pixels,
    }
}

/// Separable [1 2 1] / 4 blur with clamped edges: symmetric, so edges stay in place.
pub fn blur_121(img: &GrayImage) -> GrayImage {
    let (w, h) = (img.width as i64, img.height as i64);
    let at = |p: &[u8], x: i64, y: i64| {
        u32::from(p[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize])
    };
    let mut tmp = img.pixels.clone();
    for y in 0..h {
        for x in 0..w {
            let s =
                at(&img.pixels, x - 1, y) + 2 * at(&img.pixels, x, y) + at(&img.pixels, x + 1, y);
            tmp[(y * w + x) as usize] = ((s + 2) / 4) as u8;
        }
    }
    let mut out = tmp.clone();
    for y in 0..h {
        for x in 0..w {
            let s = at(&tmp, x, y - 1) + 2 * at(&tmp, x, y) + at(&tmp, x, y + 1);
            out[(y * w + x) as usize] = ((s + 2) / 4) as u8;
        }
    }
    GrayImage {
        width: img.width,
        height: img.height,
        pixels: out,
    }
}

pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}
