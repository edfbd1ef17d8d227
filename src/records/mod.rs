//! Run records: the run folder, the journal, atomic frame files, recovery.

pub mod compare;
pub mod documents;
pub mod error;
pub mod exr_io;
pub mod journal;
pub mod manifest;
pub mod preview;
pub mod recover;
pub mod run_dir;
pub mod storage;
mod utc;

#[cfg(test)]
pub(crate) mod test_docs;

pub use compare::comparable_records;
pub use documents::*;
pub use error::{RecordsError, RecordsResult};
pub use exr_io::{
    f32_sha256, planes_sha256, read_exr_channels, samples_sha256, write_frame_exr, write_pose_result_exr,
    ExrImage, EXR_FORMAT_VERSION,
};
pub use journal::{read_journal, truncate_uncommitted, Journal, JournalContents, TruncateReport};
pub use preview::write_preview_png;
pub use manifest::{read_manifest, write_manifest, Manifest, RunState, MANIFEST_FORMAT_VERSION};
pub use recover::{recover, RecoverReport};
pub use run_dir::{utc_now_string, RunDir};
pub use storage::{is_temp_file, write_atomic, RealStorage, RecordingStorage, Storage, StorageOp};
