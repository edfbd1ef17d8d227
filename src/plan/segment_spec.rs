//! A flat `[[segments]]` entry → its kind's typed form: each kind's keys must all be
//! there, and no other kind's key may be (a `count` in a grid is a mistake, not noise).

use super::fault::Faults;
use super::sequence::{SegmentEntry, SegmentKind, SegmentSpec};
use vilcap_scene::{InputError, InputErrorKind};

const GRID_KEYS: &[&str] = &["pan_start_deg", "pan_stop_deg", "pan_step_deg", "tilt_deg"];
const VIEWS_KEYS: &[&str] = &["views_deg"];
const DIRECTIONS_KEYS: &[&str] = &["directions_deg"];
const ADAPTIVE_KEYS: &[&str] = &["count", "chooser", "views_deg"];

impl SegmentEntry {
    pub fn typed(&self, index: usize, faults: Faults) -> Result<SegmentSpec, InputError> {
        let allowed = match self.kind {
            SegmentKind::Grid => GRID_KEYS,
            SegmentKind::Views => VIEWS_KEYS,
            SegmentKind::Directions => DIRECTIONS_KEYS,
            SegmentKind::Adaptive => ADAPTIVE_KEYS,
        };
        for (key, present) in self.present_keys() {
            if present && !allowed.contains(&key) {
                let expected = std::iter::once("kind").chain(allowed.iter().copied()).collect::<Vec<_>>().join(", ");
                let reason = format!("unknown key `{key}` for a {} segment; expected one of {expected}", self.kind.name());
                return Err(faults.entry(InputErrorKind::UnknownKey, "segments", index, key, reason));
            }
        }
        let missing = |key: &str| {
            let reason = format!("missing required key `{key}` for a {} segment", self.kind.name());
            faults.entry(InputErrorKind::MissingKey, "segments", index, key, reason)
        };
        Ok(match self.kind {
            SegmentKind::Grid => SegmentSpec::Grid {
                pan_start_deg: self.pan_start_deg.ok_or_else(|| missing("pan_start_deg"))?,
                pan_stop_deg: self.pan_stop_deg.ok_or_else(|| missing("pan_stop_deg"))?,
                pan_step_deg: self.pan_step_deg.ok_or_else(|| missing("pan_step_deg"))?,
                tilt_deg: self.tilt_deg.clone().ok_or_else(|| missing("tilt_deg"))?,
            },
            SegmentKind::Views => SegmentSpec::Views { views_deg: self.views_deg.clone().ok_or_else(|| missing("views_deg"))? },
            SegmentKind::Directions => SegmentSpec::Directions { directions_deg: self.directions_deg.clone().ok_or_else(|| missing("directions_deg"))? },
            SegmentKind::Adaptive => SegmentSpec::Adaptive {
                count: self.count.ok_or_else(|| missing("count"))?,
                chooser: self.chooser.ok_or_else(|| missing("chooser"))?,
                views_deg: self.views_deg.clone().ok_or_else(|| missing("views_deg"))?,
            },
        })
    }

    fn present_keys(&self) -> [(&'static str, bool); 8] {
        [
            ("pan_start_deg", self.pan_start_deg.is_some()),
            ("pan_stop_deg", self.pan_stop_deg.is_some()),
            ("pan_step_deg", self.pan_step_deg.is_some()),
            ("tilt_deg", self.tilt_deg.is_some()),
            ("views_deg", self.views_deg.is_some()),
            ("directions_deg", self.directions_deg.is_some()),
            ("count", self.count.is_some()),
            ("chooser", self.chooser.is_some()),
        ]
    }
}
