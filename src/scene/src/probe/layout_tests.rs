//! The convention test across layouts: a smooth probe keeps its sphere integral through
//! every layout's resampling, and a single hot pixel in each layout lands in the
//! lat-long texel of the same direction with its energy.

use std::f64::consts::PI;

use super::*;

/// A smooth, positive radiance with a known integral: ∫1 = 4π, ∫d_x = ∫d_y = 0,
/// ∫d_z² = 4π/3, and a lobe: ∫exp(k d·a) dω = 4π sinh(k)/k for unit a.
fn smooth(d: [f64; 3]) -> [f64; 3] {
    let norm = (0.3f64 * 0.3 + 0.5 * 0.5 + 0.8 * 0.8).sqrt();
    let lobe_axis = [0.3, -0.5, 0.8].map(|x: f64| x / norm);
    let along = d[0] * lobe_axis[0] + d[1] * lobe_axis[1] + d[2] * lobe_axis[2];
    [2.0 + d[0] + 0.5 * d[2] * d[2], 1.0 + 0.5 * d[1], 0.2 * (3.0 * along).exp()]
}

fn smooth_integral() -> [f64; 3] {
    [8.0 * PI + 0.5 * 4.0 * PI / 3.0, 4.0 * PI, 0.2 * 4.0 * PI * 3f64.sinh() / 3.0]
}

/// Pixels that no direction maps to hold this, so reading one shows at once.
const UNMAPPED: f32 = 1.0e6;

/// An image in `layout` whose pixels are `radiance` at the pixel centre's direction.
/// Angular-map pixels whose centre is just outside the disc (the rim pixels, which
/// the resampler may read for directions near straight back) get the back direction.
fn image_of(layout: ProbeLayout, width: usize, height: usize, radiance: impl Fn([f64; 3]) -> [f64; 3]) -> HdrImage {
    let mut rgb = Vec::with_capacity(width * height);
    for row in 0..height {
        for col in 0..width {
            let (s, t) = ((col as f64 + 0.5) / width as f64, (row as f64 + 0.5) / height as f64);
            let d = match (layout, layout.direction_from_image(s, t)) {
                (_, Some(d)) => Some(d),
                (ProbeLayout::Angular, None) => Some([-1.0, 0.0, 0.0]),
                _ => None,
            };
            rgb.push(d.map_or([UNMAPPED; 3], |d| radiance(d).map(|x| x as f32)));
        }
    }
    HdrImage::new(width, height, rgb).expect("shape")
}

fn sources() -> [(ProbeLayout, usize, usize); 4] {
    [
        (ProbeLayout::LatLong, 128, 64),
        (ProbeLayout::Angular, 128, 128),
        (ProbeLayout::CubeVerticalCross, 72, 96),
        (ProbeLayout::CubeHorizontalCross, 96, 72),
    ]
}

#[test]
fn a_smooth_probe_keeps_its_integral_through_every_layout() {
    for (layout, w, h) in sources() {
        let image = image_of(layout, w, h, smooth);
        for out_width in [64, 200] {
            let probe = layout.to_latlong(&image, out_width).expect("resample");
            assert!(probe.rgb().iter().flatten().all(|v| *v < UNMAPPED / 10.0), "{layout}: read an unmapped pixel");
            let got = probe.sphere_integral();
            for (c, (got, want)) in got.iter().zip(smooth_integral()).enumerate() {
                let rel = got / want - 1.0;
                assert!(rel.abs() < 2e-4, "{layout} {w}x{h} -> {out_width}: channel {c} off by {rel:e}");
            }
        }
    }
}

/// Solid angle of pixel (row, col), from the layout's direction map alone: the pixel is
/// cut into n × n little quads, each the sum of two spherical triangles
/// (Van Oosterom–Strackee).
fn pixel_solid_angle_sr(layout: ProbeLayout, row: usize, col: usize, width: usize, height: usize) -> f64 {
    let n = 16;
    let corner = |i: usize, j: usize| {
        let s = (col as f64 + i as f64 / n as f64) / width as f64;
        let t = (row as f64 + j as f64 / n as f64) / height as f64;
        layout.direction_from_image(s, t).expect("pixel inside the map")
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let triangle = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
        let cross = [b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]];
        2.0 * dot(a, cross).abs().atan2(1.0 + dot(a, b) + dot(b, c) + dot(c, a))
    };
    let mut total = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (corner(i, j), corner(i + 1, j), corner(i + 1, j + 1), corner(i, j + 1));
            total += triangle(a, b, c) + triangle(a, c, d);
        }
    }
    total
}

#[test]
fn a_single_hot_pixel_in_each_layout_lands_in_the_latlong_texel_of_its_direction() {
    let (out_w, out_h) = (32, 16);
    // Lat-long texels looking forward, up-ish, right, behind-left, low, near the seam;
    // at least three texels apart (across the seam too), so each hot pixel's light
    // stays within the 3 × 3 texels around its own and one image can hold all six.
    let targets = [(8, 16), (3, 10), (8, 8), (6, 2), (13, 21), (9, 31)];
    let hot = [1000.0f32, 500.0, 250.0];
    for (layout, w, h) in sources() {
        let mut rgb = vec![[0.0f32; 3]; w * h];
        let mut hot_pixels = Vec::new();
        for (row, col) in targets {
            let d = texel_direction(row, col, out_w, out_h);
            let (s, t) = layout.image_from_direction(d).expect("direction");
            let (src_row, src_col) = ((t * h as f64) as usize, (s * w as f64) as usize);
            rgb[src_row * w + src_col] = hot;
            hot_pixels.push((src_row, src_col));
        }
        let image = HdrImage::new(w, h, rgb).expect("shape");
        let probe = layout.to_latlong(&image, out_w).expect("resample");
        let red = |r: usize, c: usize| probe.texel(r, c % out_w).expect("texel")[0] as f64;

        let mut total_want = 0.0;
        for ((row, col), (src_row, src_col)) in targets.into_iter().zip(hot_pixels) {
            let mut energy = 0.0;
            for r in row - 1..=row + 1 {
                for c in col + out_w - 1..=col + out_w + 1 {
                    assert!(
                        (r, c % out_w) == (row, col) || red(r, c) < red(row, col),
                        "{layout}: hot pixel ({src_row}, {src_col}) is brighter at ({r}, {}) than at ({row}, {col})",
                        c % out_w
                    );
                    energy += red(r, c) * texel_solid_angle_sr(r, out_w, out_h);
                }
            }
            // Its energy L·Ω arrives there, measured against the pixel's own solid angle.
            let want = hot[0] as f64 * pixel_solid_angle_sr(layout, src_row, src_col, w, h);
            assert!((energy / want - 1.0).abs() < 0.02, "{layout} texel ({row},{col}): energy {energy} vs {want}");
            total_want += want;
        }
        let total = probe.sphere_integral()[0];
        assert!((total / total_want - 1.0).abs() < 0.02, "{layout}: light elsewhere: {total} vs {total_want}");
    }
}

#[test]
fn the_latlong_layout_at_its_own_width_is_the_probe_itself() {
    let image = image_of(ProbeLayout::LatLong, 64, 32, smooth);
    let probe = ProbeLayout::LatLong.to_latlong(&image, 64).expect("same size");
    assert_eq!(probe.rgb(), image.rgb());
}
