//! The pose's result for one camera, streamed: `H = Σ_j w_j a_j` with
//! `a_j = (z − pedestal) / Δt_j`, one weighted add per frame (image-formation.md,
//! Multiplexing), a per-pixel variance from the noise model in electrons, and a
//! validity mask: a saturated sample in any frame with a non-zero weight invalidates
//! that pixel.
//!
//! Work is split into fixed chunks of pixels, whatever the thread count, and every
//! reduction adds the chunks' partial sums in chunk order: the result is the same bits
//! on one thread as on many (a resumed dry run must equal an uninterrupted one).

use vilcap_api::Frame;

/// Pixels per chunk: the unit of parallel work and of reduction order.
pub const CHUNK_PIXELS: usize = 4096;

pub struct PoseAccumulator {
    pub width: u32,
    pub height: u32,
    sum: Vec<f64>,
    variance: Vec<f64>,
    valid: Vec<bool>,
    threads: usize,
}

/// The sensor's noise model, in electrons (from photon transfer; the rig's simulation
/// parameters until the calibration issue measures them).
#[derive(Debug, Clone, Copy)]
pub struct NoiseModel {
    pub electrons_per_count: f64,
    pub read_noise_electrons: f64,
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

struct FrameTerms {
    weight: f64,
    dt: f64,
    k: f64,
    saturated: u16,
    pedestal: f64,
    read_var_counts: f64,
}

fn add_chunk(t: &FrameTerms, z: &[u16], sum: &mut [f64], variance: &mut [f64], valid: &mut [bool]) {
    for i in 0..z.len() {
        if t.weight != 0.0 && z[i] >= t.saturated {
            valid[i] = false;
        }
        let counts = z[i] as f64 - t.pedestal;
        sum[i] += t.weight * counts / t.dt;
        // var(z) in counts²: shot noise of the signal plus read noise.
        let var_z = counts.max(0.0) / t.k + t.read_var_counts;
        variance[i] += t.weight * t.weight * var_z / (t.dt * t.dt);
    }
}

impl PoseAccumulator {
    pub fn new(width: u32, height: u32, threads: usize) -> Self {
        let n = (width * height) as usize;
        PoseAccumulator { width, height, sum: vec![0.0; n], variance: vec![0.0; n], valid: vec![true; n], threads: threads.max(1) }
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
        let k = noise.electrons_per_count / 10f64.powf(frame.meta.gain_db / 20.0);
        let terms = FrameTerms {
            weight,
            dt: frame.meta.exposure_secs,
            k,
            saturated: frame.saturation_counts(),
            pedestal: frame.meta.pedestal_counts,
            read_var_counts: (noise.read_noise_electrons / k).powi(2),
        };
        let chunks: Vec<_> = frame
            .samples
            .chunks(CHUNK_PIXELS)
            .zip(self.sum.chunks_mut(CHUNK_PIXELS))
            .zip(self.variance.chunks_mut(CHUNK_PIXELS))
            .zip(self.valid.chunks_mut(CHUNK_PIXELS))
            .map(|(((z, s), v), ok)| (z, s, v, ok))
            .collect();
        let per_thread = chunks.len().div_ceil(self.threads).max(1);
        let terms = &terms;
        let mut chunks = chunks;
        std::thread::scope(|scope| {
            while !chunks.is_empty() {
                let take = per_thread.min(chunks.len());
                let batch: Vec<_> = chunks.drain(..take).collect();
                scope.spawn(move || {
                    for (z, s, v, ok) in batch {
                        add_chunk(terms, z, s, v, ok);
                    }
                });
            }
        });
        Ok(())
    }

    pub fn finish(self) -> PoseResult {
        // Partial sums per fixed chunk, added in chunk order.
        let mut valid_pixels = 0u64;
        let mut total = 0.0f64;
        for (s, ok) in self.sum.chunks(CHUNK_PIXELS).zip(self.valid.chunks(CHUNK_PIXELS)) {
            let mut part = 0.0f64;
            for (v, good) in s.iter().zip(ok) {
                if *good {
                    part += v;
                    valid_pixels += 1;
                }
            }
            total += part;
        }
        let mean_value = if valid_pixels > 0 { total / valid_pixels as f64 } else { 0.0 };
        PoseResult {
            width: self.width,
            height: self.height,
            value: self.sum.iter().map(|v| *v as f32).collect(),
            valid: self.valid.iter().map(|v| if *v { 1.0 } else { 0.0 }).collect(),
            variance: self.variance.iter().map(|v| *v as f32).collect(),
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
        let noise = NoiseModel { electrons_per_count: 2.0, read_noise_electrons: 6.0 };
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
    fn black_subtraction_cancels_a_constant_signal() {
        let noise = NoiseModel { electrons_per_count: 2.0, read_noise_electrons: 6.0 };
        let f = frame(1, 10, 10);
        let mut acc = PoseAccumulator::new(10, 10, 2);
        acc.add(&f, 1.0, noise).unwrap();
        acc.add(&f, -1.0, noise).unwrap();
        let r = acc.finish();
        assert!(r.value.iter().all(|v| *v == 0.0));
        assert!(r.variance.iter().all(|v| *v > 0.0), "noise adds even where signals cancel");
    }
}
