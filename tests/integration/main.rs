//! vilcap's integration tests: one binary (linking stays cheap), one module per area.

mod support;

mod dry_run;
mod engine_states;
mod exit_states;
mod interruptions;
mod multiplexed;
mod suspend;
mod sync;
mod twin;
