//! Light spreading in the screen: L ← (1 − a) L + a · (K_σ ∗ (L m)) / (K_σ ∗ m), per
//! panel (m: the panel's pixel mask), with a separable Gaussian K_σ in projector
//! pixels. The normalisation keeps a uniform panel uniform at its edges and never
//! moves light across the fold.

use super::screen::ScreenFootprints;

fn kernel(sigma_px: f64) -> Vec<f64> {
    let r = (3.0 * sigma_px).ceil().max(1.0) as i64;
    let k: Vec<f64> = (-r..=r).map(|i| (-0.5 * (i as f64 / sigma_px).powi(2)).exp()).collect();
    let s: f64 = k.iter().sum();
    k.into_iter().map(|v| v / s).collect()
}

/// Separable blur, rows (then columns) split over threads.
fn blur(values: &[[f64; 4]], w: usize, h: usize, k: &[f64]) -> Vec<[f64; 4]> {
    let r = (k.len() / 2) as i64;
    let mut tmp = vec![[0.0; 4]; w * h];
    super::render::par_chunks(&mut tmp, w, 0, |y, row| {
        let src = &values[y * w..(y + 1) * w];
        for (x, out) in row.iter_mut().enumerate() {
            let mut acc = [0.0; 4];
            let lo = (x as i64 - r).max(0) as usize;
            let hi = ((x as i64 + r) as usize).min(w - 1);
            for xx in lo..=hi {
                let kv = k[(xx as i64 - x as i64 + r) as usize];
                let v = src[xx];
                for c in 0..4 {
                    acc[c] += kv * v[c];
                }
            }
            *out = acc;
        }
    });
    let mut out = vec![[0.0; 4]; w * h];
    super::render::par_chunks(&mut out, w, 0, |y, row| {
        let lo = (y as i64 - r).max(0) as usize;
        let hi = ((y as i64 + r) as usize).min(h - 1);
        for yy in lo..=hi {
            let kv = k[(yy as i64 - y as i64 + r) as usize];
            let src = &tmp[yy * w..(yy + 1) * w];
            for (o, v) in row.iter_mut().zip(src) {
                for c in 0..4 {
                    o[c] += kv * v[c];
                }
            }
        }
    });
    out
}

pub(crate) fn spread(radiance: &[[f64; 3]], fp: &ScreenFootprints, sigma_px: f64, fraction: f64) -> Vec<[f64; 3]> {
    let (w, h) = (fp.width_px as usize, fp.height_px as usize);
    let k = kernel(sigma_px);
    let mut out = radiance.to_vec();
    let panels = fp.pixels.iter().flatten().map(|f| f.panel).max().map_or(0, |m| m as usize + 1);
    for panel in 0..panels {
        let on = |i: usize| fp.pixels[i].is_some_and(|f| f.panel as usize == panel);
        let vals: Vec<[f64; 4]> = (0..w * h).map(|i| if on(i) { let l = radiance[i]; [l[0], l[1], l[2], 1.0] } else { [0.0; 4] }).collect();
        let b = blur(&vals, w, h, &k);
        for i in 0..w * h {
            if on(i) && b[i][3] > 0.0 {
                for c in 0..3 {
                    out[i][c] = (1.0 - fraction) * radiance[i][c] + fraction * b[i][c] / b[i][3];
                }
            }
        }
    }
    out
}
