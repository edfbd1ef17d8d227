//! Whole-file bytes of probe files: reading with the file named in the error, and
//! writing so that a crash never leaves half a probe (the bytes go to a `.partial` file
//! beside the target, which is then renamed into place, as exr_io.rs does for EXR).

use std::path::{Path, PathBuf};

use super::error::ProbeError;
use super::file_error::{ProbeFileError, ProbeFileResult};
use super::hdr_image::HdrImage;

pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> ProbeFileResult<()> {
    let io_err = |reason: String| ProbeFileError::Io { path: path.to_path_buf(), reason };
    let tmp = partial_path(path);
    std::fs::write(&tmp, bytes).map_err(|e| io_err(format!("cannot write {}: {e}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(format!("cannot move the written file into place: {e}"))
    })
}

/// A file that other tools read must not carry a NaN, an infinity or a negative value
/// either, so writers refuse them (as `write_probe_exr` does).
pub(crate) fn refuse_bad_texels(path: &Path, image: &HdrImage) -> ProbeFileResult<()> {
    let report = image.texel_report();
    if report.is_clean() {
        Ok(())
    } else {
        Err(ProbeError::BadTexels {
            source_name: path.display().to_string(),
            report: Box::new(report),
        }
        .into())
    }
}

pub(crate) fn read_all(path: &Path) -> ProbeFileResult<Vec<u8>> {
    std::fs::read(path)
        .map_err(|e| ProbeFileError::Io { path: path.to_path_buf(), reason: format!("cannot read: {e}") })
}

fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".partial");
    path.with_file_name(name)
}
