//! Multiplexed illumination (image-formation.md, Multiplexing): the designs a pose's
//! frames follow, the best weights `w` that turn their rates into the pose image
//! `H = Σ_j w_j a_j`, the predicted `var(H)` under the measured noise model, and the
//! chooser that takes the design with the lowest prediction. Pure numerics: it knows
//! neither the devices nor the twin.
//!
//! - `hadamard`: normalised Hadamard matrices (Sylvester, Paley I/II over GF(p^k),
//!   Kronecker) and `is_hadamard`.
//! - `s_matrix`: S-matrices from them, the exact `SᵀS` check and the gain check.
//! - `unknowns`: the unknowns `i_{l,L}` and `c_{l,L} = 10^L / S_l`.
//! - `design`: designs and `W̃`; the seed's block scheme, all regions per level, one at
//!   a time; fitting a design to a frame budget.
//! - `noise`: the camera noise model in electrons, and pixel samples.
//! - `prediction`: exposures with the saturation cut, the weights, `var(H)`.
//! - `chooser`: the lowest predicted pooled `var(H)`.
//! - `c_optimal`: coordinate exchange for a c-optimal design.
//! - `candidates`: every kind of design at one frame budget, and the chooser over them.

pub mod c_optimal;
pub mod candidates;
pub mod chooser;
pub mod design;
pub mod hadamard;
pub mod noise;
pub mod prediction;
pub mod s_matrix;
pub mod unknowns;

pub use candidates::{candidate_designs, choose_design, seed_block_order, Candidate, CandidateError, CandidateOptions, DesignKind};
pub use c_optimal::{c_optimal_design, c_optimal_from_best, ExchangeOptions, ExchangeOutcome};
pub use chooser::{choose, Choice, ChooseError, RankedDesign};
pub use design::{
    all_regions_per_level_design, frame_budget_variants, grouped_per_level_design,
    one_at_a_time_design, regions_grouped_by_full_scale, seed_s_matrix_design,
    unsaturated_region_groups, Design, DesignError, DesignFrame,
};
pub use hadamard::{
    build_hadamard, find_construction, hadamard, is_hadamard, Construction, HadamardError,
    PrimePower, SignMatrix, MAX_HADAMARD_ORDER,
};
pub use noise::{validate_samples, NoiseError, NoiseModel, PixelSample};
pub use prediction::{
    black_frames_rule, component_variances, predict, Prediction, PredictionError,
};
pub use s_matrix::{
    check_s_matrix, s_matrix, s_matrix_from_hadamard, s_matrix_gain_error_max,
    s_matrix_gain_report, smallest_s_matrix_order_at_least, HadamardSMatrix, SMatrixError,
    SMatrixGainRow, S_MATRIX_GAIN_CHECK_ORDERS,
};
pub use unknowns::{HdrTarget, Unknown, UnknownSpace, UnknownsError};
