//! Disk space: what a run folder will need, and refusing a run that cannot fit, before
//! the first motion rather than hours in.

use super::types::Plan;
use std::path::Path;
use vilcap_scene::{CameraSpec, InputError, InputErrorKind};

/// Every journal document is budgeted at this, whatever it holds.
pub const JOURNAL_DOCUMENT_BYTES: u64 = 2048;
/// Frames and pose results are stored as 32-bit floats per channel.
const BYTES_PER_SAMPLE: u64 = 4;
/// Pose results hold three planes: H, valid, variance.
const POSE_RESULT_PLANES: u64 = 3;
/// A pose's PNG preview, budgeted as uncompressed 8-bit RGB (an upper bound).
const PREVIEW_BYTES_PER_PIXEL: u64 = 3;

/// Bytes a run folder needs: raw frames (when kept), one pose result and one preview
/// per pose and camera, and the journal (≈ one document per frame, per pose result, per pose, and
/// 16 for the run's own).
pub fn disk_bytes(cameras: &[&CameraSpec], patterns: usize, poses: usize, keep_raw_frames: bool) -> u64 {
    let (poses, patterns) = (poses as u64, patterns as u64);
    let mut bytes = 0u64;
    for cam in cameras {
        let pixels = cam.width_px as u64 * cam.height_px as u64;
        if keep_raw_frames {
            bytes = bytes.saturating_add(poses.saturating_mul(patterns).saturating_mul(pixels * channels(cam) * BYTES_PER_SAMPLE));
        }
        bytes = bytes.saturating_add(poses.saturating_mul(pixels * (POSE_RESULT_PLANES * BYTES_PER_SAMPLE + PREVIEW_BYTES_PER_PIXEL)));
    }
    let frames = poses.saturating_mul(patterns).saturating_mul(cameras.len() as u64);
    let documents = frames.saturating_add(poses.saturating_mul(cameras.len() as u64)).saturating_add(poses).saturating_add(16);
    bytes.saturating_add(documents.saturating_mul(JOURNAL_DOCUMENT_BYTES))
}

/// Channels of a camera's frames: one for a mono format, else three.
fn channels(cam: &CameraSpec) -> u64 {
    match cam.pixel_formats.first() {
        Some(f) if !f.starts_with("mono") => 3,
        _ => 1,
    }
}

/// Refuse a plan whose run folder will not fit; the caller gives the free bytes, so a
/// test (or `VILCAP_FREE_BYTES`) can inject them.
pub fn check_disk(plan: &Plan, runs_root: &Path, free_bytes: u64) -> Result<(), InputError> {
    let needed = plan.totals.disk_bytes;
    if needed <= free_bytes {
        return Ok(());
    }
    let reason = format!("disk too small: run root {} needs {needed} bytes ({}), {free_bytes} bytes free", runs_root.display(), human_bytes(needed));
    Err(InputError::new(InputErrorKind::DiskTooSmall, &plan.sequence_source, reason))
}

/// Free bytes for an unprivileged writer on the file system of `path`, or of its
/// nearest existing ancestor (the run root need not exist yet).
pub fn free_bytes(path: &Path) -> std::io::Result<u64> {
    let mut at = path;
    // A relative path's last ancestor is "", which is the current folder.
    while !at.as_os_str().is_empty() && !at.exists() {
        at = at.parent().ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no existing ancestor"))?;
    }
    let at = if at.as_os_str().is_empty() { Path::new(".") } else { at };
    let c_path = std::ffi::CString::new(at.as_os_str().as_encoded_bytes())
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidInput, "path contains a NUL byte"))?;
    // SAFETY: statvfs writes only into the zeroed struct we own; the path is NUL-terminated.
    let mut stat: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c_path.as_ptr(), &mut stat) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok((stat.f_bavail as u64).saturating_mul(stat.f_frsize as u64))
}

/// `120.6 KiB`: binary units, one decimal; plain bytes below 1 KiB.
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}
