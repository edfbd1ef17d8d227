//! Integration tests of the multiplexing crate: the prediction against a Monte-Carlo
//! simulation of the camera, the chooser in three noise regimes, and the seed scheme's
//! gains. One binary, so linking stays cheap.

mod prediction_vs_simulation;
mod regimes;
mod seed_gains;
mod simulator;
