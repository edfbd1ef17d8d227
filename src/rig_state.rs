//! Where each rig's pan/tilt was left, and from which side its backlash was last taken
//! up. A unit keeps only its single-turn angle across a power cycle (a Dynamixel loses
//! its multi-turn offset), so the controller remembers the rest. One small JSON file per
//! rig under the runs root, written atomically at every checkpoint and at cleanup.

use crate::records::{utc_now_string, write_atomic, RecordsError, Storage};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use vilcap_api::PanTiltPosition;

pub const RIG_STATE_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ApproachDirection {
    /// Both axes reached their last position moving in the positive direction.
    FromBelow,
    /// The last motion was not a planned approach (a park, a halt): the side is unknown.
    Unknown,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigState {
    pub format_version: u32,
    pub rig: String,
    pub pan_tilt: PanTiltPosition,
    pub approach: ApproachDirection,
    /// The run that left it there.
    pub run: String,
    pub updated_utc: String,
}

pub struct RigStateStore {
    path: PathBuf,
}

impl RigStateStore {
    pub fn new(runs_root: &Path, rig: &str) -> Self {
        RigStateStore { path: runs_root.join("rig-state").join(format!("{rig}.json")) }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The last state, `None` when this rig has none yet. A file that does not parse
    /// is an error: guessing where a unit is could drive it into its stops.
    pub fn load(&self) -> Result<Option<RigState>, RecordsError> {
        match std::fs::read_to_string(&self.path) {
            Ok(text) => {
                let state: RigState = serde_json::from_str(&text)
                    .map_err(|e| RecordsError::Json { path: self.path.clone(), reason: e.to_string() })?;
                if state.format_version != RIG_STATE_FORMAT_VERSION {
                    return Err(RecordsError::Json {
                        path: self.path.clone(),
                        reason: format!("format version {} (this build reads {RIG_STATE_FORMAT_VERSION})", state.format_version),
                    });
                }
                Ok(Some(state))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(RecordsError::io(&self.path, "read rig state", e)),
        }
    }

    pub fn save(&self, storage: &dyn Storage, rig: &str, run: &str, pan_tilt: PanTiltPosition, approach: ApproachDirection) -> Result<(), RecordsError> {
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| RecordsError::io(dir, "create rig-state folder", e))?;
        }
        let state = RigState {
            format_version: RIG_STATE_FORMAT_VERSION,
            rig: rig.to_string(),
            pan_tilt,
            approach,
            run: run.to_string(),
            updated_utc: utc_now_string(),
        };
        let bytes = serde_json::to_vec_pretty(&state).map_err(|e| RecordsError::Json { path: self.path.clone(), reason: e.to_string() })?;
        write_atomic(storage, &self.path, &bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::RealStorage;

    #[test]
    fn the_state_round_trips_and_a_missing_one_is_none() {
        let tmp = tempfile::tempdir().unwrap();
        let store = RigStateStore::new(tmp.path(), "sim");
        assert_eq!(store.load().unwrap(), None);
        let p = PanTiltPosition { pan_rad: 0.25, tilt_rad: -0.5 };
        store.save(&RealStorage, "sim", "demo-1", p, ApproachDirection::FromBelow).unwrap();
        let s = store.load().unwrap().unwrap();
        assert_eq!((s.pan_tilt, s.approach, s.run.as_str()), (p, ApproachDirection::FromBelow, "demo-1"));
        std::fs::write(store.path(), "{").unwrap();
        assert!(store.load().is_err(), "a corrupt state is an error, not a guess");
    }
}
