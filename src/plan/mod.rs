//! Sequences (TOML) → validated, explicit plans.

pub mod types;

pub use types::*;
