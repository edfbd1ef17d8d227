//! The storage layer through which every record file is written, and the one
//! atomic-replace recipe built on it.
//!
//! Why a trait: the durability recipe (write temp, fsync, rename, fsync dir) is only
//! correct if the steps happen in that order, and the only way to test an order is
//! to record it. `RecordingStorage` does that while still touching the real disk.

use super::error::{IoContext, RecordsError, RecordsResult};
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub trait Storage: Send + Sync {
    /// Create (or truncate) `path` and write all of `bytes`.
    fn write_new(&self, path: &Path, bytes: &[u8]) -> io::Result<()>;
    fn fsync_file(&self, path: &Path) -> io::Result<()>;
    fn rename(&self, from: &Path, to: &Path) -> io::Result<()>;
    /// Make a directory's entries (a rename, a new file) durable.
    fn fsync_dir(&self, dir: &Path) -> io::Result<()>;
    fn remove_file(&self, path: &Path) -> io::Result<()>;
}

/// `std::fs`, nothing more.
#[derive(Debug, Default, Clone, Copy)]
pub struct RealStorage;

impl Storage for RealStorage {
    fn write_new(&self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        let mut file = File::create(path)?;
        file.write_all(bytes)
    }

    fn fsync_file(&self, path: &Path) -> io::Result<()> {
        // Opened for writing: some platforms refuse fsync on read-only handles.
        fs::OpenOptions::new().write(true).open(path)?.sync_all()
    }

    fn rename(&self, from: &Path, to: &Path) -> io::Result<()> {
        fs::rename(from, to)
    }

    fn fsync_dir(&self, dir: &Path) -> io::Result<()> {
        File::open(dir)?.sync_all()
    }

    fn remove_file(&self, path: &Path) -> io::Result<()> {
        fs::remove_file(path)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum StorageOp {
    Write(PathBuf),
    FsyncFile(PathBuf),
    Rename(PathBuf, PathBuf),
    FsyncDir(PathBuf),
    Remove(PathBuf),
}

/// Real storage that also logs every operation, in order, for tests.
#[derive(Debug, Default)]
pub struct RecordingStorage {
    inner: RealStorage,
    ops: Mutex<Vec<StorageOp>>,
}

impl RecordingStorage {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn ops(&self) -> Vec<StorageOp> {
        self.ops.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }

    fn log(&self, op: StorageOp) {
        // A poisoned log is still a log: a panicking test thread must not hide ops.
        self.ops.lock().unwrap_or_else(|p| p.into_inner()).push(op);
    }
}

impl Storage for RecordingStorage {
    fn write_new(&self, path: &Path, bytes: &[u8]) -> io::Result<()> {
        self.log(StorageOp::Write(path.to_path_buf()));
        self.inner.write_new(path, bytes)
    }

    fn fsync_file(&self, path: &Path) -> io::Result<()> {
        self.log(StorageOp::FsyncFile(path.to_path_buf()));
        self.inner.fsync_file(path)
    }

    fn rename(&self, from: &Path, to: &Path) -> io::Result<()> {
        self.log(StorageOp::Rename(from.to_path_buf(), to.to_path_buf()));
        self.inner.rename(from, to)
    }

    fn fsync_dir(&self, dir: &Path) -> io::Result<()> {
        self.log(StorageOp::FsyncDir(dir.to_path_buf()));
        self.inner.fsync_dir(dir)
    }

    fn remove_file(&self, path: &Path) -> io::Result<()> {
        self.log(StorageOp::Remove(path.to_path_buf()));
        self.inner.remove_file(path)
    }
}

const TEMP_MARKER: &str = ".tmp-";

/// The temp file `write_atomic` uses for `path`: hidden, in the same directory (so
/// the rename cannot cross file systems), tagged with our pid (so two processes never
/// share one).
pub fn temp_path_for(path: &Path) -> RecordsResult<PathBuf> {
    let name = path.file_name().ok_or_else(|| RecordsError::Io {
        path: path.to_path_buf(),
        op: "name a temp file for",
        source: io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
    })?;
    let temp_name = format!(
        ".{}{}{}",
        name.to_string_lossy(),
        TEMP_MARKER,
        std::process::id()
    );
    Ok(path.with_file_name(temp_name))
}

/// Whether a file name is one of `write_atomic`'s temp files (left behind by a crash).
pub fn is_temp_file(name: &str) -> bool {
    if !name.starts_with('.') {
        return false;
    }
    match name.rfind(TEMP_MARKER) {
        Some(at) => {
            let pid = &name[at + TEMP_MARKER.len()..];
            at > 1 && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
        }
        None => false,
    }
}

/// Replace `path` with `bytes` so that after a crash the file holds either the old
/// contents or the new, never a mix: write temp, fsync temp, rename, fsync dir.
pub fn write_atomic(storage: &dyn Storage, path: &Path, bytes: &[u8]) -> RecordsResult<()> {
    let temp = temp_path_for(path)?;
    storage.write_new(&temp, bytes).ctx(&temp, "write")?;
    storage.fsync_file(&temp).ctx(&temp, "fsync")?;
    crate::crash::point("storage.after-write");
    storage
        .rename(&temp, path)
        .ctx(path, "rename temp file onto")?;
    crate::crash::point("storage.after-rename");
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        // A bare file name lives in the current directory.
        _ => Path::new("."),
    };
    storage.fsync_dir(parent).ctx(parent, "fsync directory")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomic_op_order_is_write_fsync_rename_fsync_dir() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("manifest.json");
        let storage = RecordingStorage::new();
        write_atomic(&storage, &path, b"hello").expect("write_atomic");

        let temp = temp_path_for(&path).expect("temp path");
        assert_eq!(
            storage.ops(),
            vec![
                StorageOp::Write(temp.clone()),
                StorageOp::FsyncFile(temp.clone()),
                StorageOp::Rename(temp.clone(), path.clone()),
                StorageOp::FsyncDir(dir.path().to_path_buf()),
            ]
        );
        assert_eq!(fs::read(&path).expect("read back"), b"hello");
        assert!(!temp.exists(), "temp file must be gone after the rename");
        let leftovers: Vec<_> = fs::read_dir(dir.path())
            .expect("read_dir")
            .filter_map(|e| e.ok())
            .filter(|e| is_temp_file(&e.file_name().to_string_lossy()))
            .collect();
        assert!(leftovers.is_empty());
    }

    #[test]
    fn write_atomic_replaces_existing_contents() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("a.json");
        write_atomic(&RealStorage, &path, b"old contents").expect("first");
        write_atomic(&RealStorage, &path, b"new").expect("second");
        assert_eq!(fs::read(&path).expect("read back"), b"new");
    }

    #[test]
    fn temp_names_are_recognised_and_others_are_not() {
        let temp = temp_path_for(Path::new("/x/cam0-p01.exr")).expect("temp path");
        let name = temp
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        assert!(is_temp_file(&name), "{name}");
        assert!(!is_temp_file("cam0-p01.exr"));
        assert!(!is_temp_file(".hidden"));
        assert!(!is_temp_file(".x.tmp-"));
        assert!(!is_temp_file(".x.tmp-12a"));
        assert!(!is_temp_file("x.tmp-12"));
    }
}
