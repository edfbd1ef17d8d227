//! Run records: the run folder, the journal, atomic frame files, recovery.

pub mod documents;

pub use documents::*;
