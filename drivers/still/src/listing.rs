//! Which files in a folder are stills: by extension, so that a tether program's sidecars
//! (.xmp), logs and temporary names (`.part`, hidden `.name.XXXX` of rsync) never enter a
//! sequence. The format itself is then told by the file's first bytes.

use crate::error::StillError;
use std::path::{Path, PathBuf};

/// Extensions taken by default, compared without regard to case.
pub const DEFAULT_EXTENSIONS: &[&str] = &["dng", "tif", "tiff", "jpg", "jpeg"];

pub(crate) fn is_candidate(path: &Path, extensions: &[String]) -> bool {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else { return false };
    if name.starts_with('.') {
        return false;
    }
    let Some(ext) = path.extension().and_then(|e| e.to_str()) else { return false };
    extensions.iter().any(|e| e.eq_ignore_ascii_case(ext))
}

pub(crate) fn default_extensions() -> Vec<String> {
    DEFAULT_EXTENSIONS.iter().map(|s| s.to_string()).collect()
}

/// The still files directly in `dir`, by file name (camera counters are zero-padded, so
/// name order is shooting order until the counter wraps; the matcher checks capture times).
pub(crate) fn list_stills(dir: &Path, extensions: &[String]) -> Result<Vec<PathBuf>, StillError> {
    let io = |e: std::io::Error| StillError::Io { path: dir.into(), message: e.to_string() };
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io)? {
        let entry = entry.map_err(io)?;
        let path = entry.path();
        // Follows symbolic links: a linked-in photo is a photo.
        if is_candidate(&path, extensions) && std::fs::metadata(&path).is_ok_and(|m| m.is_file()) {
            out.push(path);
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sidecars_hidden_and_temporary_files_are_not_stills() {
        let ext = default_extensions();
        assert!(is_candidate(Path::new("/x/IMG_0001.DNG"), &ext));
        assert!(is_candidate(Path::new("/x/a.tiff"), &ext));
        assert!(!is_candidate(Path::new("/x/IMG_0001.xmp"), &ext));
        assert!(!is_candidate(Path::new("/x/.IMG_0001.dng.Xy12"), &ext));
        assert!(!is_candidate(Path::new("/x/IMG_0001.dng.part"), &ext));
        assert!(!is_candidate(Path::new("/x/README"), &ext));
    }
}
