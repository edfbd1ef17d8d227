//! Choosing a design by predicted pooled `var(H)` (image-formation.md, Multiplexing:
//! "choose by predicted var(H), checked against the measured one").

use nalgebra::DVector;

use crate::design::Design;
use crate::noise::{validate_samples, NoiseError, NoiseModel, PixelSample};
use crate::prediction::{predict, Prediction};
use crate::unknowns::HdrTarget;

/// One candidate's place in the ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct RankedDesign {
    pub design_name: String,
    /// `None` when the design cannot make `H` here (see `rejected_because`).
    pub predicted_var_h_pooled: Option<f64>,
    pub rejected_because: Option<String>,
}

/// The chosen design, its weights and prediction, and every candidate ranked (lowest
/// predicted pooled `var(H)` first, then the rejected ones in input order).
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    pub design: Design,
    /// One per frame, black frames included: `H = Σ_j w_j z_j`.
    pub weights: DVector<f64>,
    pub predicted_var_h_pooled: f64,
    pub prediction: Prediction,
    pub ranking: Vec<RankedDesign>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ChooseError {
    #[error("no candidate designs")]
    NoDesigns,
    #[error(transparent)]
    Noise(#[from] NoiseError),
    #[error("no candidate can make H: {}", reasons.join("; "))]
    NoneFeasible { reasons: Vec<String> },
}

/// The candidate with the lowest predicted pooled `var(H)`; ties go to the earlier one.
/// Bad noise or samples are errors; a design that cannot make `H` is only rejected.
pub fn choose(
    designs: &[Design],
    target: &HdrTarget,
    noise: &NoiseModel,
    samples: &[PixelSample],
) -> Result<Choice, ChooseError> {
    if designs.is_empty() {
        return Err(ChooseError::NoDesigns);
    }
    noise.validate()?;
    validate_samples(samples, target.space().unknown_count())?;

    let outcomes: Vec<_> = designs
        .iter()
        .map(|d| predict(d, target, noise, samples))
        .collect();
    let mut order: Vec<usize> = (0..designs.len()).collect();
    let key = |i: &usize| {
        outcomes[*i]
            .as_ref()
            .map(|p| p.var_h_pooled)
            .unwrap_or(f64::INFINITY)
    };
    order.sort_by(|a, b| key(a).total_cmp(&key(b)));

    let ranking = order
        .iter()
        .map(|&i| match &outcomes[i] {
            Ok(p) => RankedDesign {
                design_name: designs[i].name.clone(),
                predicted_var_h_pooled: Some(p.var_h_pooled),
                rejected_because: None,
            },
            Err(e) => RankedDesign {
                design_name: designs[i].name.clone(),
                predicted_var_h_pooled: None,
                rejected_because: Some(e.to_string()),
            },
        })
        .collect();

    let best = order[0];
    match &outcomes[best] {
        Ok(prediction) => Ok(Choice {
            design: designs[best].clone(),
            weights: prediction.weights.clone(),
            predicted_var_h_pooled: prediction.var_h_pooled,
            prediction: prediction.clone(),
            ranking,
        }),
        Err(_) => Err(ChooseError::NoneFeasible {
            reasons: outcomes
                .iter()
                .filter_map(|o| o.as_ref().err().map(|e| e.to_string()))
                .collect(),
        }),
    }
}
