//! Sequences (TOML) → validated, explicit plans.

pub mod compile;
pub mod directions;
pub mod disk;
mod fault;
mod locate;
pub mod multiplex;
mod parse;
mod poses;
pub mod probe;
pub mod schedule;
mod segment_spec;
pub mod sequence;
pub mod source;
pub mod summary;
mod timeline;
pub mod types;
mod validate;

#[cfg(test)]
mod compile_tests;
#[cfg(test)]
mod error_tests;
#[cfg(test)]
mod probe_tests;
#[cfg(test)]
mod multiplex_tests;
#[cfg(test)]
mod test_fixture;

pub use compile::{compile, CompileOptions};
pub use disk::{check_disk, free_bytes, human_bytes};
pub use parse::parse_sequence;
pub use schedule::{approach_point, approach_secs, expand_pose, frame_code, pose_body_secs, step_secs, steps_per_pose};
pub use source::{resolve_rig, SequenceSource};
pub use summary::summary;
pub use types::*;
