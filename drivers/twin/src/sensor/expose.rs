//! One exposure: irradiance on the photosites to raw counts, with the noise where
//! `image-formation.md` puts it (in electrons, before the response and quantisation).
//!
//! Per photosite, with `K_eff = K / gain`:
//!
//! ```text
//! e = Poisson(η Δt X + I_dark Δt) + N(0, σ_read²),  then e = min(e, full well)
//! z = clamp(round(f(e / K_eff) + pedestal), 0, 2^bits − 1)
//! ```
//!
//! The full-well clip comes after the read noise, as the plain simulator has it, so a
//! saturated photosite reads one exact value. There is no clip at zero electrons: read
//! noise is added in the readout chain to a signal that may dip below the reset level,
//! and the pedestal exists so that the ADC, not the charge, is where zero would clip; a
//! clip at 0 e would bias a dark pixel's mean upward by up to 0.4 σ_read.
//!
//! Poisson draws are exact at every mean (rand_distr: Knuth's product method below 12,
//! Ahrens & Dieter's 1982 rejection method above, whose cost does not grow with the
//! mean), so no normal approximation is used: the normal's skewness error, 1/√λ, is
//! still 1 % at 10⁴ e, which a 10⁵-sample variance check could see in the tails. Only a mean beyond `Poisson::MAX_LAMBDA` (1.8e19 e, a photosite a billion
//! times past any full well) skips the draw: its value is clipped to the full well
//! either way, so the draw could not change the result.

use super::error::SensorError;
use super::image::Image;
use super::model::SensorModel;
use super::response::Curve;
use super::seed::block_rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson, StandardNormal};

/// Rows that share one generator. Fixed, and independent of the thread count, so that
/// splitting the rows among threads cannot change what any photosite draws.
pub const ROWS_PER_BLOCK: u32 = 16;

/// Raw counts of one exposure, row-major, one sample per photosite.
#[derive(Debug, Clone, PartialEq)]
pub struct RawFrame {
    pub samples: Vec<u16>,
    pub width: u32,
    pub height: u32,
    pub exposure_secs: f64,
    /// True where the photosite hit the full well or the ADC's top: the twin's own
    /// knowledge, to check the capture's validity mask (which sees only the counts).
    pub saturated: Vec<bool>,
}

impl RawFrame {
    pub fn saturated_count(&self) -> usize {
        self.saturated.iter().filter(|s| **s).count()
    }
}

/// What every photosite of one exposure shares, computed once.
struct Readout {
    quantum_efficiency: f64,
    exposure_secs: f64,
    dark_electrons: f64,
    read_noise_electrons: f64,
    full_well_electrons: f64,
    electrons_per_count: f64,
    pedestal_counts: f64,
    saturation_counts: f64,
    curve: Curve,
}

impl Readout {
    /// One photosite: its counts and whether it saturated.
    fn sample(&self, photons_per_sec: f64, rng: &mut ChaCha8Rng) -> (u16, bool) {
        let mean_electrons = self.quantum_efficiency * self.exposure_secs * photons_per_sec + self.dark_electrons;
        let collected = if mean_electrons <= 0.0 {
            0.0
        } else if mean_electrons > Poisson::<f64>::MAX_LAMBDA {
            mean_electrons
        } else {
            // `new` only fails for a mean outside (0, MAX_LAMBDA], excluded just above.
            Poisson::new(mean_electrons).map(|p| p.sample(rng)).unwrap_or(mean_electrons)
        };
        let read: f64 = StandardNormal.sample(rng);
        let electrons = collected + self.read_noise_electrons * read;
        let full = electrons >= self.full_well_electrons;
        let electrons = electrons.min(self.full_well_electrons);
        let counts = (self.curve.forward(electrons / self.electrons_per_count) + self.pedestal_counts).round();
        let counts = counts.clamp(0.0, self.saturation_counts);
        (counts as u16, full || counts >= self.saturation_counts)
    }
}

impl SensorModel {
    /// Expose `irradiance` (photons per second per photosite, vignetting and, for a Bayer
    /// sensor, the colour filter already applied: see `mosaic`) for `exposure_secs`.
    ///
    /// The result depends on the model, the irradiance, the exposure and `seed` alone,
    /// never on `threads` (0 counts as 1). The caller derives `seed` per exposure, e.g.
    /// with `exposure_seed` from the run seed, the camera and the exposure's clock time.
    pub fn expose(&self, irradiance: &Image<f64>, exposure_secs: f64, seed: u64, threads: usize) -> Result<RawFrame, SensorError> {
        self.validate()?;
        if !(exposure_secs.is_finite() && exposure_secs >= 0.0) {
            return Err(SensorError::Exposure(exposure_secs));
        }
        if let Some((index, value)) = irradiance.pixels().iter().copied().enumerate().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
            return Err(SensorError::Irradiance { index, value });
        }
        let readout = Readout {
            quantum_efficiency: self.quantum_efficiency,
            exposure_secs,
            dark_electrons: self.dark_current_electrons_per_sec * exposure_secs,
            read_noise_electrons: self.read_noise_electrons,
            full_well_electrons: self.full_well_electrons,
            electrons_per_count: self.effective_electrons_per_count(),
            pedestal_counts: self.pedestal_counts,
            saturation_counts: self.saturation_counts() as f64,
            curve: self.response.curve(self.full_scale_counts())?,
        };
        let (width, height) = (irradiance.width(), irradiance.height());
        let n = irradiance.pixels().len();
        let mut samples = vec![0u16; n];
        let mut saturated = vec![false; n];

        // Whole blocks per thread, so a block's generator never straddles two threads.
        let blocks = height.div_ceil(ROWS_PER_BLOCK) as usize;
        let threads = threads.clamp(1, blocks);
        let blocks_per_thread = blocks.div_ceil(threads);
        let block_len = ROWS_PER_BLOCK as usize * width as usize;
        let chunk_len = blocks_per_thread * block_len;
        let readout = &readout;
        std::thread::scope(|scope| {
            let mut workers = Vec::new();
            let chunks = samples.chunks_mut(chunk_len).zip(saturated.chunks_mut(chunk_len)).zip(irradiance.pixels().chunks(chunk_len));
            for (chunk_index, ((out, sat), light)) in chunks.enumerate() {
                let first_block = chunk_index * blocks_per_thread;
                let work = move || expose_blocks(readout, seed, first_block, block_len, light, out, sat);
                let worker = std::thread::Builder::new().name("vilcap-twin-sensor".into()).spawn_scoped(scope, work);
                workers.push(worker.map_err(|e| SensorError::Thread(e.to_string()))?);
            }
            for worker in workers {
                worker.join().map_err(|_| SensorError::Thread("a sensor worker panicked".into()))?;
            }
            Ok::<(), SensorError>(())
        })?;
        Ok(RawFrame { samples, width, height, exposure_secs, saturated })
    }
}

/// Consecutive blocks of rows, starting at block `first_block`, each from its own stream.
fn expose_blocks(readout: &Readout, seed: u64, first_block: usize, block_len: usize, light: &[f64], out: &mut [u16], sat: &mut [bool]) {
    let blocks = out.chunks_mut(block_len).zip(sat.chunks_mut(block_len)).zip(light.chunks(block_len));
    for (i, ((out, sat), light)) in blocks.enumerate() {
        let mut rng = block_rng(seed, (first_block + i) as u64);
        for ((o, s), x) in out.iter_mut().zip(sat.iter_mut()).zip(light) {
            (*o, *s) = readout.sample(*x, &mut rng);
        }
    }
}
