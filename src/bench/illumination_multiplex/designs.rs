//! The candidate designs of a regime, each at the same frame budget (black frames
//! counted in it): `vilcap_multiplex::candidate_designs`, the ones a capture chooses
//! among per pose, with the regime's seven regions in one S-matrix block.

use vilcap_multiplex::{candidate_designs, CandidateOptions};
pub use vilcap_multiplex::{Candidate, DesignKind};

use super::regimes::Regime;

/// Frames per pose, black frames included (two per unknown).
pub const FRAME_BUDGET: usize = 28;
pub const MIN_BLACK_FRAMES: usize = 1;
/// The seed's S-matrix order: one block over the seven regions.
pub const S_MATRIX_ORDER: usize = 7;
/// Pixels the exchange predicts over (a stride of the pool, plus the brightest pixel
/// of every unknown so its saturation cuts are the pool's): every evaluation is a
/// prediction, and the pool's 10⁵ pixels would make the search take minutes.
pub const EXCHANGE_SAMPLES: usize = 800;

pub fn candidates(regime: &Regime) -> Result<Vec<Candidate>, String> {
    let options = CandidateOptions { s_matrix_order: Some(S_MATRIX_ORDER), exchange_samples: EXCHANGE_SAMPLES, ..CandidateOptions::new(FRAME_BUDGET, MIN_BLACK_FRAMES) };
    candidate_designs(&regime.target, &regime.noise, &regime.samples, &options).map_err(|e| e.to_string())
}
