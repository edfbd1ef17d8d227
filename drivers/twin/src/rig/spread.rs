//! Light spreading in the screen: L ← (1 − a) L + a · (K_σ ∗ (L m)) / (K_σ ∗ m), per
//! panel (m: the panel's pixel mask), with a separable Gaussian K_σ in projector
//! pixels. The normalisation keeps a uniform panel uniform at its edges and never
//! moves light across the fold.
//!
//! Frame-independent parts are tabulated once per rig (`SpreadTables`): the kernel,
//! each panel's bounding box of pixels (light outside it is zero, so the blur runs over
//! the box only), 1/(K_σ ∗ m) per pixel, and the spread flat field. A frame's light is
//! L = G (l + b) with l = M g(v) and b = black + flare the same everywhere, so
//!
//! ```text
//! S[L] = (1 − a) G (l + b) + a · [ K_σ ∗ (G l m) + b · K_σ ∗ (G m) ] / (K_σ ∗ m)
//! ```
//!
//! and only G l is blurred per frame (`SpreadTables::frame`). The blurred share is
//! computed in f32 (it is `a` ≈ 3 % of the light, so f32 rounding is ~1e-9 of L); both
//! passes are multiply-adds over contiguous slices (one per kernel tap), split over
//! rows, each row computed alone: the result does not depend on the thread count.

use super::render::{par_chunks, Scratch};
use super::screen::ScreenFootprints;

fn kernel(sigma_px: f64) -> Vec<f64> {
    let r = (3.0 * sigma_px).ceil().max(1.0) as i64;
    let k: Vec<f64> = (-r..=r).map(|i| (-0.5 * (i as f64 / sigma_px).powi(2)).exp()).collect();
    let s: f64 = k.iter().sum();
    k.into_iter().map(|v| v / s).collect()
}

/// One panel's bounding box of pixels, [x0, x1) × [y0, y1).
#[derive(Debug, Clone, Copy)]
struct PanelBox {
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

impl PanelBox {
    fn width(&self) -> usize {
        self.x1 - self.x0
    }
    fn height(&self) -> usize {
        self.y1 - self.y0
    }
}

/// `o[x] += k_t · s[x + t]` for every tap t and 0 ≤ x, x + t < len (ch channels each).
#[inline]
fn taps(o: &mut [f32], s: &[f32], ch: usize, k: &[f32]) {
    let r = (k.len() / 2) as isize;
    let len = (o.len() / ch) as isize;
    for (t, kv) in (-r..=r).zip(k) {
        let lo = (-t).max(0);
        let hi = (len - t).min(len);
        if hi <= lo {
            continue;
        }
        let o = &mut o[lo as usize * ch..hi as usize * ch];
        let i = &s[(lo + t) as usize * ch..(hi + t) as usize * ch];
        for (a, b) in o.iter_mut().zip(i) {
            *a += kv * b;
        }
    }
}

/// The horizontal pass over a box: `row(y, scratch)` fills row y's values (bw × ch).
/// `tmp` is resized to the box and overwritten.
fn horizontal(tmp: &mut Vec<f32>, bw: usize, bh: usize, ch: usize, k: &[f32], row: impl Fn(usize, &mut [f32]) + Sync) {
    tmp.resize(bw * bh * ch, 0.0);
    par_chunks(tmp, bw * ch, 0, |y, out| {
        let mut s = vec![0f32; bw * ch];
        row(y, &mut s);
        out.fill(0.0);
        taps(out, &s, ch, k);
    });
}

/// The vertical pass of row y (box rows of `tmp`, bw × ch each) into `out`.
#[inline]
fn vertical_row(tmp: &[f32], bh: usize, y: usize, k: &[f32], out: &mut [f32]) {
    let r = (k.len() / 2) as isize;
    let row = out.len();
    for (t, kv) in (-r..=r).zip(k) {
        let yy = y as isize + t;
        if yy < 0 || yy >= bh as isize {
            continue;
        }
        let i = &tmp[yy as usize * row..(yy as usize + 1) * row];
        for (a, b) in out.iter_mut().zip(i) {
            *a += kv * b;
        }
    }
}

/// Frame-independent tables of the spreading (per rig).
#[derive(Debug)]
pub(crate) struct SpreadTables {
    kernel: Vec<f32>,
    fraction: f64,
    width: usize,
    /// Per pixel: its panel, `u8::MAX` off the screen.
    panel_of: Vec<u8>,
    /// Per panel (`None`: no pixels).
    boxes: Vec<Option<PanelBox>>,
    /// Per pixel: 1 / (K_σ ∗ m) of its panel (0 off the screen).
    inv_norm: Vec<f32>,
    /// Per pixel: (K_σ ∗ G m) / (K_σ ∗ m).
    gain_blur: Vec<f32>,
    /// S[G] per pixel: a uniform frame's light is this times one colour.
    spread_gain: Vec<f64>,
    /// The horizontal pass's buffer, reused across frames.
    scratch: Scratch<f32>,
}

impl SpreadTables {
    pub(crate) fn new(fp: &ScreenFootprints, gain: &[f64], sigma_px: f64, fraction: f64) -> SpreadTables {
        let (w, h) = (fp.width_px as usize, fp.height_px as usize);
        let kernel: Vec<f32> = kernel(sigma_px).into_iter().map(|v| v as f32).collect();
        let panel_of: Vec<u8> = fp.pixels.iter().map(|f| f.map_or(u8::MAX, |f| f.panel)).collect();
        let panels = panel_of.iter().filter(|p| **p != u8::MAX).map(|p| *p as usize + 1).max().unwrap_or(0);
        let mut boxes: Vec<Option<PanelBox>> = vec![None; panels];
        for (i, p) in panel_of.iter().enumerate() {
            if *p == u8::MAX {
                continue;
            }
            let (x, y) = (i % w, i / w);
            let b = boxes[*p as usize].get_or_insert(PanelBox { x0: x, x1: x + 1, y0: y, y1: y + 1 });
            b.x0 = b.x0.min(x);
            b.x1 = b.x1.max(x + 1);
            b.y0 = b.y0.min(y);
            b.y1 = b.y1.max(y + 1);
        }
        let mut t = SpreadTables { kernel, fraction, width: w, panel_of, boxes, inv_norm: vec![0.0; w * h], gain_blur: vec![0.0; w * h], spread_gain: gain.to_vec(), scratch: Scratch::default() };
        for k in 0..panels {
            let Some(b) = t.boxes[k] else { continue };
            let (bw, bh) = (b.width(), b.height());
            // Channel 0: the mask; channel 1: G on the mask.
            let mut tmp = Vec::new();
            horizontal(&mut tmp, bw, bh, 2, &t.kernel, |y, s| {
                for x in 0..bw {
                    let i = (b.y0 + y) * w + b.x0 + x;
                    if t.panel_of[i] as usize == k {
                        s[2 * x] = 1.0;
                        s[2 * x + 1] = gain[i] as f32;
                    }
                }
            });
            let mut out = vec![0f32; 2 * bw];
            for y in 0..bh {
                out.fill(0.0);
                vertical_row(&tmp, bh, y, &t.kernel, &mut out);
                for x in 0..bw {
                    let i = (b.y0 + y) * w + b.x0 + x;
                    let (m, g) = (out[2 * x], out[2 * x + 1]);
                    if t.panel_of[i] as usize == k && m > 0.0 {
                        t.inv_norm[i] = 1.0 / m;
                        t.gain_blur[i] = g / m;
                        t.spread_gain[i] = (1.0 - fraction) * gain[i] + fraction * f64::from(t.gain_blur[i]);
                    }
                }
            }
        }
        t
    }

    /// S[G] per pixel.
    pub(crate) fn spread_gain(&self) -> &[f64] {
        &self.spread_gain
    }

    /// S[G (l + b)] into `out` (module doc): `light` is l per pixel (f32, interleaved
    /// RGB, row-major). Only the panels' pixels are written (`out` is zero elsewhere on
    /// entry).
    pub(crate) fn frame(&self, light: &[f32], gain: &[f64], b: [f64; 3], out: &mut [[f64; 3]]) {
        let (a, w) = (self.fraction, self.width);
        for (k, bx) in self.boxes.iter().enumerate() {
            let Some(bx) = *bx else { continue };
            let (bw, bh) = (bx.width(), bx.height());
            let mut tmp = self.scratch.take(0);
            horizontal(&mut tmp, bw, bh, 3, &self.kernel, |y, s| {
                let base = (bx.y0 + y) * w + bx.x0;
                let l = &light[3 * base..3 * (base + bw)];
                for (x, (s, l)) in s.chunks_exact_mut(3).zip(l.chunks_exact(3)).enumerate() {
                    if self.panel_of[base + x] as usize == k {
                        let g = gain[base + x] as f32;
                        for c in 0..3 {
                            s[c] = g * l[c];
                        }
                    }
                }
            });
            par_chunks(&mut out[bx.y0 * w..bx.y1 * w], w, 0, |y, row| {
                let mut blurred = vec![0f32; 3 * bw];
                vertical_row(&tmp, bh, y, &self.kernel, &mut blurred);
                let base = (bx.y0 + y) * w;
                for x in bx.x0..bx.x1 {
                    let i = base + x;
                    if self.panel_of[i] as usize != k {
                        continue;
                    }
                    let (inv, gb) = (self.inv_norm[i], f64::from(self.gain_blur[i]));
                    let l = &light[3 * i..3 * i + 3];
                    let bl = &blurred[3 * (x - bx.x0)..3 * (x - bx.x0) + 3];
                    let o = &mut row[x];
                    for c in 0..3 {
                        o[c] = (1.0 - a) * gain[i] * (f64::from(l[c]) + b[c]) + a * (f64::from(bl[c] * inv) + b[c] * gb);
                    }
                }
            });
            self.scratch.put(tmp);
        }
    }
}
