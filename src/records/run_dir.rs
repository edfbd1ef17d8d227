//! A run folder, `runs/<name>-<yyyymmddThhmmssZ>-<4 hex>/`, and where each record
//! lives inside it. A folder is created exactly once and never reused: a second run
//! with the same name gets a new id, so no run's records can be overwritten.

use super::error::{IoContext, RecordsError, RecordsResult};
use super::utc;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::SystemTime;

pub const JOURNAL_FILE: &str = "journal.jsonl";
pub const MANIFEST_FILE: &str = "manifest.json";
pub const LOG_FILE: &str = "vilcap.log";
pub const CONTROL_FILE: &str = "control.jsonl";
pub const LOCK_FILE: &str = "lock";
pub const FRAMES_DIR: &str = "frames";
pub const POSES_DIR: &str = "poses";

/// How many suffixes to try before giving up: a collision needs two runs of one name
/// in the same second, so 16 tries is already paranoid.
const CREATE_ATTEMPTS: u32 = 16;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    pub path: PathBuf,
    pub name: String,
    pub id: String,
}

/// RFC 3339 UTC with milliseconds, for `wall_utc` fields: `2026-12-12T13:45:01.123Z`.
pub fn utc_now_string() -> String {
    utc::rfc3339_millis(SystemTime::now())
}

pub fn validate_run_name(name: &str) -> RecordsResult<()> {
    let invalid = |reason: &str| {
        Err(RecordsError::InvalidName {
            name: name.to_string(),
            reason: reason.to_string(),
        })
    };
    if name.is_empty() {
        return invalid("a run name must not be empty");
    }
    if !name
        .bytes()
        .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
    {
        return invalid("only letters, digits, '.', '_' and '-' are allowed");
    }
    Ok(())
}

/// Four hex digits that differ between processes (pid) and between calls (a counter
/// and the clock's nanoseconds), so retries after a collision get a fresh suffix.
fn unique_suffix() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let count = COUNTER.fetch_add(1, Ordering::Relaxed);
    let nanos = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| u64::from(d.subsec_nanos()))
        .unwrap_or(0);
    // splitmix64 finaliser: spreads every input bit over the 16 we keep.
    let mut x =
        u64::from(std::process::id()) << 32 ^ nanos ^ count.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 31;
    format!("{:04x}", x & 0xffff)
}

impl RunDir {
    /// Create a fresh run folder under `runs_root` (created if missing).
    pub fn create(runs_root: &Path, name: &str) -> RecordsResult<RunDir> {
        validate_run_name(name)?;
        fs::create_dir_all(runs_root).ctx(runs_root, "create runs folder")?;
        let mut last_path = runs_root.to_path_buf();
        for _ in 0..CREATE_ATTEMPTS {
            let id = format!(
                "{}-{}",
                utc::compact_secs(SystemTime::now()),
                unique_suffix()
            );
            let path = runs_root.join(format!("{name}-{id}"));
            // `create_dir`, not `create_dir_all`: an existing folder must be an error.
            match fs::create_dir(&path) {
                Ok(()) => {
                    let run = RunDir {
                        path,
                        name: name.to_string(),
                        id,
                    };
                    for sub in [FRAMES_DIR, POSES_DIR] {
                        let dir = run.path.join(sub);
                        fs::create_dir(&dir).ctx(&dir, "create folder")?;
                    }
                    return Ok(run);
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_path = path,
                Err(e) => return Err(RecordsError::io(path, "create run folder", e)),
            }
        }
        Err(RecordsError::Exists { path: last_path })
    }

    /// The run folders under `runs_root`, sorted by name (so by time within a name).
    /// Other entries (the rig-state folder, stray files) are not runs and are skipped.
    pub fn list(runs_root: &Path) -> RecordsResult<Vec<RunDir>> {
        let entries = match std::fs::read_dir(runs_root) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(e) => return Err(RecordsError::io(runs_root, "list runs", e)),
        };
        let mut runs: Vec<RunDir> = entries.flatten().filter_map(|e| RunDir::open(&e.path()).ok()).collect();
        runs.sort_by(|a, b| a.path.cmp(&b.path));
        Ok(runs)
    }

    /// Open an existing run folder; it must hold a journal, or at least the plan a
    /// run writes before its journal (a run cut short before its first document).
    pub fn open(path: &Path) -> RecordsResult<RunDir> {
        let not_a_run = |reason: String| RecordsError::NotARun {
            path: path.to_path_buf(),
            reason,
        };
        if !path.join(JOURNAL_FILE).is_file() && !path.join("plan.json").is_file() {
            return Err(not_a_run(format!("it has neither {JOURNAL_FILE} nor plan.json")));
        }
        let folder = path
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| not_a_run("the folder name is not UTF-8".to_string()))?;
        // `<name>-<stamp>-<hex>`; the name itself may contain '-'.
        let mut parts = folder.rsplitn(3, '-');
        let (suffix, stamp, name) = match (parts.next(), parts.next(), parts.next()) {
            (Some(s), Some(t), Some(n)) if !n.is_empty() => (s, t, n),
            _ => {
                return Err(not_a_run(format!(
                    "folder name {folder:?} is not <name>-<stamp>-<suffix>"
                )))
            }
        };
        Ok(RunDir {
            path: path.to_path_buf(),
            name: name.to_string(),
            id: format!("{stamp}-{suffix}"),
        })
    }

    pub fn journal_path(&self) -> PathBuf {
        self.path.join(JOURNAL_FILE)
    }
    pub fn manifest_path(&self) -> PathBuf {
        self.path.join(MANIFEST_FILE)
    }
    pub fn log_path(&self) -> PathBuf {
        self.path.join(LOG_FILE)
    }
    pub fn control_path(&self) -> PathBuf {
        self.path.join(CONTROL_FILE)
    }
    pub fn lock_path(&self) -> PathBuf {
        self.path.join(LOCK_FILE)
    }

    /// `frames/pose-0003/cam0-p01.exr`, relative to the run folder (as journaled).
    pub fn frame_rel_path(&self, pose_index: usize, camera: &str, pattern_index: usize) -> String {
        format!("{FRAMES_DIR}/pose-{pose_index:04}/{camera}-p{pattern_index:02}.exr")
    }

    /// A frame rejected by the sync check (the `attempt`-th grab of its step), beside
    /// the accepted ones: `frames/pose-0003/cam0-p02-rejected-1.exr`.
    pub fn rejected_frame_rel_path(&self, pose_index: usize, camera: &str, pattern_index: usize, attempt: u32) -> String {
        format!("{FRAMES_DIR}/pose-{pose_index:04}/{camera}-p{pattern_index:02}-rejected-{attempt}.exr")
    }

    /// `poses/pose-0003-cam0.exr`, relative to the run folder (as journaled).
    pub fn pose_result_rel_path(&self, pose_index: usize, camera: &str) -> String {
        format!("{POSES_DIR}/pose-{pose_index:04}-{camera}.exr")
    }

    /// `previews/pose-0003-cam0.png`: what a person looks at.
    pub fn preview_rel_path(&self, pose_index: usize, camera: &str) -> String {
        format!("previews/pose-{pose_index:04}-{camera}.png")
    }

    pub fn abs(&self, rel: &str) -> PathBuf {
        self.path.join(rel)
    }

    /// The absolute path of `rel`, with its parent folder created (a pose's frame
    /// folder is made on first use).
    pub fn prepare_file(&self, rel: &str) -> RecordsResult<PathBuf> {
        let path = self.abs(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).ctx(parent, "create folder")?;
        }
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn create_makes_a_fresh_folder_with_subfolders() {
        let root = tempfile::tempdir().expect("tempdir");
        let runs = root.path().join("runs");
        let run = RunDir::create(&runs, "bunny-1").expect("create");
        assert!(run.path.starts_with(&runs));
        assert!(run.path.join("frames").is_dir());
        assert!(run.path.join("poses").is_dir());
        assert_eq!(run.name, "bunny-1");
        let folder = run
            .path
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        assert_eq!(folder, format!("bunny-1-{}", run.id));
        // id: yyyymmddThhmmssZ-hhhh
        let (stamp, suffix) = run.id.split_once('-').expect("two parts");
        assert_eq!(stamp.len(), 16, "{stamp}");
        assert!(stamp.ends_with('Z') && stamp.as_bytes()[8] == b'T');
        assert_eq!(suffix.len(), 4);
        assert!(suffix
            .bytes()
            .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase()));
    }

    #[test]
    fn two_runs_of_one_name_never_share_a_folder() {
        let root = tempfile::tempdir().expect("tempdir");
        let a = RunDir::create(root.path(), "same").expect("a");
        let b = RunDir::create(root.path(), "same").expect("b");
        assert_ne!(a.path, b.path);
    }

    #[test]
    fn invalid_names_are_refused() {
        let root = tempfile::tempdir().expect("tempdir");
        for bad in ["", "a/b", "has space", "é"] {
            let err = RunDir::create(root.path(), bad).expect_err(bad);
            assert!(
                matches!(err, RecordsError::InvalidName { .. }),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn open_requires_a_journal_and_parses_name_and_id() {
        let root = tempfile::tempdir().expect("tempdir");
        let run = RunDir::create(root.path(), "my-scan").expect("create");
        let err = RunDir::open(&run.path).expect_err("no journal yet");
        assert!(matches!(err, RecordsError::NotARun { .. }), "{err}");

        fs::write(run.journal_path(), b"").expect("journal");
        let opened = RunDir::open(&run.path).expect("open");
        assert_eq!(opened, run);
    }

    #[test]
    fn record_paths_follow_the_layout() {
        let run = RunDir {
            path: PathBuf::from("/runs/x-20260101T000000Z-abcd"),
            name: "x".into(),
            id: "20260101T000000Z-abcd".into(),
        };
        assert_eq!(
            run.frame_rel_path(3, "cam0", 1),
            "frames/pose-0003/cam0-p01.exr"
        );
        assert_eq!(
            run.pose_result_rel_path(3, "cam0"),
            "poses/pose-0003-cam0.exr"
        );
        assert_eq!(run.journal_path(), run.path.join("journal.jsonl"));
        assert_eq!(run.manifest_path(), run.path.join("manifest.json"));
        assert_eq!(run.log_path(), run.path.join("vilcap.log"));
        assert_eq!(run.control_path(), run.path.join("control.jsonl"));
        assert_eq!(run.lock_path(), run.path.join("lock"));
        assert_eq!(run.abs("poses/a.exr"), run.path.join("poses/a.exr"));
    }

    #[test]
    fn utc_now_string_has_rfc3339_millisecond_shape() {
        let now = utc_now_string();
        assert_eq!(now.len(), 24, "{now}");
        assert!(now.ends_with('Z') && &now[10..11] == "T" && &now[19..20] == ".");
    }
}
