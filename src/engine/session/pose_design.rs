//! A multiplexed pose's design (`[multiplex]`, plan/multiplex.rs): what each frame slot
//! shows, for how long, and with what weight in `H`.
//!
//! The rates the chooser weighs are predicted from the calibration before anything is
//! shown: the composer's light of every (region, level) pair on reference normals at
//! the object (`PatternComposer::level_light`), seen on a Lambertian point of the plan's
//! reference albedo, in electrons (`ρ/π · E · K`, K the camera's electrons per count), one
//! sample per normal and colour channel; the noise model is the camera's (read noise,
//! gain, full well or the converter's top, dark current: the calibration's photon
//! transfer and dark signal in a capture that has them, else the rig's simulation). The chooser
//! (`vilcap_multiplex::choose_design`) takes the design with the lowest predicted pooled
//! `var(H)` among every kind at the plan's frame budget, or the plan names one. `H`'s
//! coefficients are `10^L` in every region (all regions share the screen's scale).
//! The prediction is deterministic, so a resumed pose chooses the same.

use super::steps::StepError;
use super::*;
use crate::plan::PlanMultiplex;
use crate::records::PoseDesignDoc;
use vilcap_multiplex::{candidate_designs, choose, CandidateOptions, DesignKind, HdrTarget, NoiseModel as DesignNoise, PixelSample, UnknownSpace};

/// Expected electrons of the brightest sample at most this share of the full well.
const FULL_WELL_FILL_FRACTION: f64 = 0.8;
/// Bounds the c-optimal search at a pose: each of its evaluations is a prediction, about
/// `frames · unknowns²` multiply-adds, so a large grid searches less rather than stall
/// the rig (the plans above use the search's own limits: 16 frames × 12 unknowns).
const EXCHANGE_WORK_PER_POSE: f64 = 2e9;

/// One pose's design, by frame slot.
#[derive(Debug, Clone)]
pub(super) struct PoseDesign {
    pub levels: Vec<Vec<Option<i32>>>,
    pub exposures_secs: Vec<f64>,
    pub weights: Vec<f64>,
    pub doc: PoseDesignDoc,
}

impl PoseDesign {
    pub fn is_black(&self, slot: usize) -> bool {
        self.levels[slot].iter().all(Option::is_none)
    }
}

impl Session {
    /// The camera's noise in the design crate's terms, for the plan's first camera.
    fn design_noise(&self, m: &PlanMultiplex) -> Result<DesignNoise, StepError> {
        let name = self.plan.template.cameras.first().ok_or_else(|| StepError::Data("the plan has no camera".into()))?;
        let cam = self.rig.cameras.iter().find(|c| &c.name == name).ok_or_else(|| StepError::Data(format!("rig has no camera `{name}`")))?;
        let k = self.noise.electrons_per_count;
        let k_at_gain = k / 10f64.powf(m.gain_db / 20.0);
        let adc_top_e = (((1u64 << cam.bit_depth.clamp(1, 16)) - 1) as f64) * k_at_gain;
        let full_well_e = self.noise.full_well_electrons.map_or(adc_top_e, |fw| fw.min(adc_top_e));
        let dark_current_e_per_s = self.dark_current_electrons_per_sec;
        Ok(DesignNoise {
            dark_current_e_per_s,
            read_noise_e: self.noise.read_noise_electrons,
            electrons_per_count: k_at_gain,
            full_well_e,
            max_exposure_secs: m.exposure_secs,
            full_well_fill_fraction: FULL_WELL_FILL_FRACTION,
        })
    }

    /// The design for this view: predicted rates, then the chooser (or the named kind).
    pub(super) fn pose_design(&self, m: &PlanMultiplex, view: View) -> Result<PoseDesign, StepError> {
        let probe = self.plan.probe.as_ref().ok_or_else(|| StepError::Data("[multiplex] without a probe".into()))?;
        let space = UnknownSpace::new(m.region_count(), probe.level_min, probe.level_max).map_err(|e| StepError::Data(e.to_string()))?;
        let light = {
            let mut composer = self.composer.lock().unwrap_or_else(|e| e.into_inner());
            let composer = composer.as_mut().ok_or_else(|| StepError::Data("a multiplexed plan, but this run has no compositor".into()))?;
            if composer.region_count() != m.region_count() {
                return Err(StepError::Data(format!("the compositor has {} regions; the plan multiplexes {}", composer.region_count(), m.region_count())));
            }
            composer.level_light(view).map_err(|e| StepError::Data(format!("predicting the levels' light: {e}")))?
        };
        let noise = self.design_noise(m)?;
        let to_e = m.reference_albedo / std::f64::consts::PI * self.noise.electrons_per_count;
        let mut samples = Vec::new();
        for (n, black) in light.black.iter().enumerate() {
            for (ch, black_ch) in black.iter().enumerate() {
                let rates = (0..space.unknown_count())
                    .map(|u| {
                        let unknown = space.unknown(u).expect("u < unknown_count");
                        to_e * light.lit[unknown.region][(unknown.level - space.level_min()) as usize][n][ch]
                    })
                    .collect();
                samples.push(PixelSample { component_rates_e_per_s: rates, black_rate_e_per_s: to_e * black_ch });
            }
        }
        // c = 10^L in every region; a pair that shows nothing here is known to be zero:
        // it is not captured, and no design needs to separate it.
        let empty: Vec<bool> = (0..space.unknown_count())
            .map(|u| {
                let unknown = space.unknown(u).expect("u < unknown_count");
                light.lit_pixels[unknown.region][(unknown.level - space.level_min()) as usize] == 0
            })
            .collect();
        let target = HdrTarget::new(space, &vec![1.0; m.region_count()]).and_then(|t| t.with_empty_unknowns(empty)).map_err(|e| StepError::Data(e.to_string()))?;
        let mut options = CandidateOptions::new(m.frames, m.min_black_frames);
        let work_per_evaluation = (m.frames * space.unknown_count() * space.unknown_count()) as f64;
        options.exchange.max_evaluations = ((EXCHANGE_WORK_PER_POSE / work_per_evaluation) as usize).clamp(100, options.exchange.max_evaluations);
        let candidates = candidate_designs(&target, &noise, &samples, &options).map_err(|e| StepError::Data(format!("multiplexing designs: {e}")))?;
        let named = m.design.as_deref().and_then(DesignKind::from_slug);
        let pool: Vec<_> = match named {
            Some(kind) => candidates.iter().filter(|c| c.kind == kind).collect(),
            None => candidates.iter().collect(),
        };
        if pool.is_empty() {
            let built: Vec<&str> = candidates.iter().map(|c| c.kind.slug()).collect();
            return Err(StepError::Data(format!("the plan names design `{}`, which cannot be built here (built: {})", m.design.as_deref().unwrap_or(""), built.join(", "))));
        }
        let designs: Vec<_> = pool.iter().map(|c| c.design.clone()).collect();
        let choice = choose(&designs, &target, &noise, &samples).map_err(|e| StepError::Data(format!("choosing the design: {e}")))?;
        let kind = pool.iter().find(|c| c.design == choice.design).map_or(DesignKind::AllRegions, |c| c.kind);
        let min_exposure = self.rig.cameras.iter().filter(|c| self.plan.template.cameras.contains(&c.name)).map(|c| c.exposure_min_secs).fold(0.0, f64::max);
        let exposures_secs: Vec<f64> = choice.prediction.exposures_secs.iter().map(|e| e.max(min_exposure)).collect();
        // What a slot shows: a pair that is empty here shows nothing whatever the design
        // names, so a frame of empty pairs only is a black frame (and is recorded so).
        let levels: Vec<Vec<Option<i32>>> = choice
            .design
            .frames
            .iter()
            .map(|f| {
                f.level_of_region
                    .iter()
                    .enumerate()
                    .map(|(region, level)| level.filter(|l| space.index(region, *l).is_some_and(|u| !target.is_empty_unknown(u))))
                    .collect()
            })
            .collect();
        let weights: Vec<f64> = choice.weights.iter().copied().collect();
        if levels.len() != m.frames {
            return Err(StepError::Data(format!("design {} has {} frames for the plan's {}", choice.design.name, levels.len(), m.frames)));
        }
        let doc = PoseDesignDoc {
            kind: kind.slug().into(),
            name: choice.design.name.clone(),
            chosen: named.is_none(),
            predicted_var_h_e2_per_s2: choice.predicted_var_h_pooled,
            levels_of_frames: levels.clone(),
            exposures_secs: exposures_secs.clone(),
            weights: weights.clone(),
            ranking: choice
                .ranking
                .iter()
                .map(|r| {
                    let kind = pool.iter().find(|c| c.design.name == r.design_name).map_or("", |c| c.kind.slug());
                    (format!("{kind}: {}", r.design_name), r.predicted_var_h_pooled)
                })
                .collect(),
        };
        Ok(PoseDesign { levels, exposures_secs, weights, doc })
    }
}
