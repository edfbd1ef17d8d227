//! The pose's result for one camera, streamed: `H = Σ_j w_j a_j` with
//! `a_j = (z − pedestal) / Δt_j`, one weighted add per frame (image-formation.md,
//! Multiplexing), a per-pixel variance from the noise model in electrons, and a
//! validity mask: a saturated sample in any frame with a non-zero weight invalidates
//! that pixel.

use vilcap_api::Frame;

pub struct PoseAccumulator {
    pub width: u32,
    pub height: u32,
    sum: Vec<f64>,
    variance: Vec<f64>,
    valid: Vec<bool>,
    frames: usize,
}

/// The sensor's noise model, in electrons (from photon transfer; the rig's simulation
/// parameters until the calibration issue measures them).
#[derive(Debug, Clone, Copy)]
pub struct NoiseModel {
    pub electrons_per_count: f64,
    pub read_noise_electrons: f64,
}

pub struct PoseResult {
    pub width: u32,
    pub height: u32,
    pub value: Vec<f32>,
    pub valid: Vec<f32>,
    pub variance: Vec<f32>,
    pub valid_pixels: u64,
    pub mean_value: f64,
}

impl PoseAccumulator {
    pub fn new(width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        PoseAccumulator { width, height, sum: vec![0.0; n], variance: vec![0.0; n], valid: vec![true; n], frames: 0 }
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
        let dt = frame.meta.exposure_secs;
        let gain = 10f64.powf(frame.meta.gain_db / 20.0);
        let k = noise.electrons_per_count / gain;
        let saturated = frame.saturation_counts();
        let pedestal = frame.meta.pedestal_counts;
        let read_var_counts = (noise.read_noise_electrons / k).powi(2);
        for (i, &z) in frame.samples.iter().enumerate() {
            if weight != 0.0 && z >= saturated {
                self.valid[i] = false;
            }
            let counts = z as f64 - pedestal;
            self.sum[i] += weight * counts / dt;
            // var(z) in counts²: shot noise of the signal plus read noise.
            let var_z = counts.max(0.0) / k + read_var_counts;
            self.variance[i] += weight * weight * var_z / (dt * dt);
        }
        self.frames += 1;
        Ok(())
    }

    pub fn finish(self) -> PoseResult {
        let valid_pixels = self.valid.iter().filter(|v| **v).count() as u64;
        let mean_value = if valid_pixels > 0 {
            self.sum.iter().zip(&self.valid).filter(|(_, v)| **v).map(|(s, _)| *s).sum::<f64>() / valid_pixels as f64
        } else {
            0.0
        };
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
