//! The pose's result for one camera, streamed: `H = Σ_j w_j a_j` with
//! `a_j = (z − pedestal) / Δt_j`, one weighted add per frame (image-formation.md,
//! Multiplexing), a per-pixel variance from the noise model in electrons, and a
//! validity mask: a saturated sample in any frame with a non-zero weight invalidates
//! that pixel.
//!
//! Each pixel's sums depend only on its own samples, in frame order, and the one
//! reduction (the mean) adds fixed chunks' partial sums in chunk order: the result is
//! the same bits on one thread as on many (a resumed dry run must equal an
//! uninterrupted one).

use vilcap_api::Frame;

/// Pixels per chunk: the unit of parallel work and of reduction order.
pub const CHUNK_PIXELS: usize = 4096;

pub struct PoseAccumulator {
    pub width: u32,
    pub height: u32,
    sum: Vec<f32>,
    variance: Vec<f32>,
    /// 1 while every weighted sample of the pixel was below saturation.
    valid: Vec<u8>,
    threads: usize,
}

/// The sensor's noise model, in electrons (from photon transfer; the rig's simulation
/// parameters until the calibration issue measures them).
#[derive(Debug, Clone, Copy)]
pub struct NoiseModel {
    pub electrons_per_count: f64,
    pub read_noise_electrons: f64,
    /// Where the photosite clips, where known: at low gain a sensor's full well can
    /// come before the converter's top code, and a clipped pixel then reads below it.
    /// `None`: only the top code counts as saturated.
    pub full_well_electrons: Option<f64>,
}

/// A camera's measured noise (the calibration's photon transfer and dark signal), which
/// a capture uses in place of the rig's simulation parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraNoise {
    pub electrons_per_count: f64,
    pub read_noise_electrons: f64,
    pub full_well_electrons: f64,
    pub dark_current_electrons_per_sec: f64,
}

impl NoiseModel {
    /// The lowest code a saturated photosite of this frame reads: the converter's top,
    /// or the full well's code at the frame's gain where that comes first.
    pub fn saturation_counts(&self, meta: &vilcap_api::FrameMeta) -> u16 {
        let top = ((1u32 << meta.bit_depth.clamp(1, 16)) - 1) as f64;
        let k = self.electrons_per_count / 10f64.powf(meta.gain_db / 20.0);
        let full = self.full_well_electrons.map_or(f64::INFINITY, |fw| (fw / k + meta.pedestal_counts).round());
        top.min(full).max(0.0) as u16
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct PoseResult {
    pub width: u32,
    pub height: u32,
    pub value: Vec<f32>,
    pub valid: Vec<f32>,
    pub variance: Vec<f32>,
    pub valid_pixels: u64,
    pub mean_value: f64,
}

/// One frame's linearisation as tables over every raw code: what the sample adds to
/// `H` (`w (z − pedestal) / Δt`) and to its variance (`w² var(z) / Δt²`, shot noise of
/// the signal plus read noise, in counts²), so the per-pixel work is two loads and two
/// adds whatever the response. Codes at or above saturation invalidate the pixel.
struct FrameTables {
    value: Vec<f32>,
    variance: Vec<f32>,
    saturated: u16,
    weighted: bool,
}

impl FrameTables {
    fn new(weight: f64, dt: f64, k: f64, pedestal: f64, read_var_counts: f64, bit_depth: u32, saturated: u16) -> FrameTables {
        let codes = 1usize << bit_depth.clamp(1, 16);
        let mut value = Vec::with_capacity(codes);
        let mut variance = Vec::with_capacity(codes);
        for z in 0..codes {
            let counts = z as f64 - pedestal;
            value.push((weight * counts / dt) as f32);
            let var_z = counts.max(0.0) / k + read_var_counts;
            variance.push((weight * weight * var_z / (dt * dt)) as f32);
        }
        FrameTables { value, variance, saturated, weighted: weight != 0.0 }
    }
}

fn add_chunk(t: &FrameTables, z: &[u16], sum: &mut [f32], variance: &mut [f32], valid: &mut [u8]) {
    let last = t.value.len() - 1;
    for i in 0..z.len() {
        // Codes beyond the bit depth cannot come from the sensor; clamp them to its top,
        // where they count as saturated.
        let code = (z[i] as usize).min(last);
        sum[i] += t.value[code];
        variance[i] += t.variance[code];
        valid[i] &= u8::from(!t.weighted || z[i] < t.saturated);
    }
}

impl PoseAccumulator {
    pub fn new(width: u32, height: u32, threads: usize) -> Self {
        let n = (width * height) as usize;
        PoseAccumulator { width, height, sum: vec![0.0; n], variance: vec![0.0; n], valid: vec![1; n], threads: threads.max(1) }
    }

    /// Add one frame with its weight. Frames of another size are refused (a changed
    /// ROI mid-pose would mix pixels).
    pub fn add(&mut self, frame: &Frame, weight: f64, noise: NoiseModel) -> Result<(), String> {
        if (frame.meta.width, frame.meta.height) != (self.width, self.height) || frame.meta.pixel_format.channels() != 1 {
            return Err(format!(
                "frame {}x{} ({}) does not match the pose's {}x{} mono accumulator",
                frame.meta.width,
                frame.meta.height,
                frame.meta.pixel_format.name(),
                self.width,
                self.height
            ));
        }
        if frame.samples.len() != self.sum.len() {
            return Err(format!("frame holds {} samples for {}x{} pixels", frame.samples.len(), self.width, self.height));
        }
        let k = noise.electrons_per_count / 10f64.powf(frame.meta.gain_db / 20.0);
        let tables = FrameTables::new(
            weight,
            frame.meta.exposure_secs,
            k,
            frame.meta.pedestal_counts,
            (noise.read_noise_electrons / k).powi(2),
            frame.meta.bit_depth,
            noise.saturation_counts(&frame.meta),
        );
        let per_thread = self.sum.len().div_ceil(CHUNK_PIXELS).div_ceil(self.threads).max(1) * CHUNK_PIXELS;
        let tables = &tables;
        std::thread::scope(|scope| {
            for (((z, s), v), ok) in frame
                .samples
                .chunks(per_thread)
                .zip(self.sum.chunks_mut(per_thread))
                .zip(self.variance.chunks_mut(per_thread))
                .zip(self.valid.chunks_mut(per_thread))
            {
                scope.spawn(move || add_chunk(tables, z, s, v, ok));
            }
        });
        Ok(())
    }

    /// Pixels that are not the scene (the frame code's witness card, whose cells change
    /// from frame to frame): invalid, with no value and no variance. `rect` is in this
    /// result's pixels; the part outside is ignored.
    pub fn exclude(&mut self, rect: vilcap_api::PixelRect) {
        let (x1, y1) = ((rect.x.saturating_add(rect.width)).min(self.width), (rect.y.saturating_add(rect.height)).min(self.height));
        for y in rect.y.min(y1)..y1 {
            for x in rect.x.min(x1)..x1 {
                let i = (y * self.width + x) as usize;
                self.sum[i] = 0.0;
                self.variance[i] = 0.0;
                self.valid[i] = 0;
            }
        }
    }

    /// Divide the result by `factor` (the lamp's brightness relative to the run's
    /// reference): values by it, variances by its square.
    pub fn divide_by(&mut self, factor: f64) {
        let (v, var) = ((1.0 / factor) as f32, (1.0 / (factor * factor)) as f32);
        self.sum.iter_mut().for_each(|s| *s *= v);
        self.variance.iter_mut().for_each(|s| *s *= var);
    }

    pub fn finish(self) -> PoseResult {
        // Partial sums per fixed chunk, added in chunk order.
        let mut valid_pixels = 0u64;
        let mut total = 0.0f64;
        for (s, ok) in self.sum.chunks(CHUNK_PIXELS).zip(self.valid.chunks(CHUNK_PIXELS)) {
            let mut part = 0.0f64;
            for (v, good) in s.iter().zip(ok) {
                if *good == 1 {
                    part += f64::from(*v);
                    valid_pixels += 1;
                }
            }
            total += part;
        }
        let mean_value = if valid_pixels > 0 { total / valid_pixels as f64 } else { 0.0 };
        PoseResult {
            width: self.width,
            height: self.height,
            value: self.sum,
            valid: self.valid.iter().map(|v| f32::from(*v)).collect(),
            variance: self.variance,
            valid_pixels,
            mean_value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_api::{ClockTime, FrameMeta, PixelFormat};

    fn frame(seed: u32, w: u32, h: u32) -> Frame {
        let samples = (0..w * h).map(|i| ((i.wrapping_mul(2654435761).wrapping_add(seed) >> 20) % 4096) as u16).collect();
        Frame {
            meta: FrameMeta {
                camera: "c".into(),
                sequence_number: 0,
                exposure_secs: 0.013,
                gain_db: 2.0,
                pixel_format: PixelFormat::Mono16,
                bit_depth: 12,
                pedestal_counts: 64.0,
                exposure_start: ClockTime::ZERO,
                device_timestamp_secs: None,
                received: ClockTime::ZERO,
                width: w,
                height: h,
            },
            samples,
        }
    }

    fn run(threads: usize) -> PoseResult {
        let noise = NoiseModel { electrons_per_count: 2.0, read_noise_electrons: 6.0, full_well_electrons: None };
        let (w, h) = (333, 101); // several chunks and a ragged last one
        let mut acc = PoseAccumulator::new(w, h, threads);
        for (j, weight) in [1.0, -1.0, 0.5].into_iter().enumerate() {
            acc.add(&frame(j as u32 * 7919, w, h), weight, noise).unwrap();
        }
        acc.finish()
    }

    #[test]
    fn the_result_is_the_same_bits_on_one_two_and_five_threads() {
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(5));
        assert_eq!(one.mean_value.to_bits(), run(2).mean_value.to_bits());
        // Saturated samples (4095 at 12 bits) in weighted frames invalidate pixels.
        assert!(one.valid_pixels < (333 * 101) as u64);
    }

    #[test]
    fn a_pixel_clipped_at_full_well_below_the_top_code_is_invalid() {
        // 8 000 e⁻ at 2 e⁻/count over a pedestal of 64 clip at code 4064 of 4095.
        let noise = NoiseModel { electrons_per_count: 2.0, read_noise_electrons: 6.0, full_well_electrons: Some(8000.0) };
        let mut f = frame(1, 4, 1);
        f.meta.gain_db = 0.0;
        f.samples = vec![4064, 4063, 100, 4095];
        assert_eq!(noise.saturation_counts(&f.meta), 4064);
        let mut acc = PoseAccumulator::new(4, 1, 1);
        acc.add(&f, 1.0, noise).unwrap();
        assert_eq!(acc.finish().valid, vec![0.0, 1.0, 1.0, 0.0]);
        // At 12 dB the converter's top comes first.
        f.meta.gain_db = 12.0;
        assert_eq!(noise.saturation_counts(&f.meta), 4095);
    }

    #[test]
    fn black_subtraction_cancels_a_constant_signal() {
        let noise = NoiseModel { electrons_per_count: 2.0, read_noise_electrons: 6.0, full_well_electrons: None };
        let f = frame(1, 10, 10);
        let mut acc = PoseAccumulator::new(10, 10, 2);
        acc.add(&f, 1.0, noise).unwrap();
        acc.add(&f, -1.0, noise).unwrap();
        let r = acc.finish();
        assert!(r.value.iter().all(|v| *v == 0.0));
        assert!(r.variance.iter().all(|v| *v > 0.0), "noise adds even where signals cancel");
    }
}
