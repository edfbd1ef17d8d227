//! The values one projector primary can actually show: `ĝ_k = (g(k/255) − g(0)) /
//! (g(1) − g(0))` for `k = 0..=255`, from the calibrated response. Relative to the
//! black drive, because the black frames subtract `g(0)` along with the rest of the
//! black light; normalised so that full drive shows 1.

use thiserror::Error;
use vilcap_scene::calibration::{Channel, ProjectorResponse, DRIVE_LEVELS};

#[derive(Debug, Clone, PartialEq)]
pub struct Showable {
    /// `ĝ_k` per primary (R, G, B), non-decreasing, `ĝ_0 = 0`, `ĝ_255 = 1`.
    pub tables: [[f32; DRIVE_LEVELS]; 3],
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShowableError {
    #[error("projector response, {channel}: {reason}")]
    Response { channel: &'static str, reason: String },
}

impl Showable {
    pub fn from_response(response: &ProjectorResponse) -> Result<Showable, ShowableError> {
        let mut tables = [[0f32; DRIVE_LEVELS]; 3];
        for (c, (channel, name)) in [(Channel::Red, "red_rel"), (Channel::Green, "green_rel"), (Channel::Blue, "blue_rel")].into_iter().enumerate() {
            let t = response.table(channel);
            if t.len() != DRIVE_LEVELS {
                return Err(ShowableError::Response { channel: name, reason: format!("{} entries, not {DRIVE_LEVELS}", t.len()) });
            }
            let (lo, hi) = (t[0], t[DRIVE_LEVELS - 1]);
            if !(hi > lo) || !lo.is_finite() || !hi.is_finite() {
                return Err(ShowableError::Response { channel: name, reason: "full drive shows no more than black".into() });
            }
            if let Some(k) = t.windows(2).position(|w| !(w[1] >= w[0])) {
                return Err(ShowableError::Response { channel: name, reason: format!("not monotonic at k = {}", k + 1) });
            }
            for k in 0..DRIVE_LEVELS {
                tables[c][k] = ((t[k] - lo) / (hi - lo)) as f32;
            }
            // Exact ends, whatever the rounding: the split relies on them.
            tables[c][0] = 0.0;
            tables[c][DRIVE_LEVELS - 1] = 1.0;
        }
        Ok(Showable { tables })
    }

    /// The showable values of [`gamma_with_knee_response`].
    pub fn gamma_with_knee(gamma: f64, knee_drive: f64) -> Showable {
        Showable::from_response(&gamma_with_knee_response(gamma, knee_drive)).expect("a gamma curve is monotonic and not constant")
    }

    /// The largest `k` with `ĝ_k ≤ t` (0 for `t < ĝ_1`; the table starts at 0). The same
    /// binary search as the compositing shader: 8 halvings over 256 entries.
    pub fn floor_index(&self, primary: usize, t: f32) -> u8 {
        let table = &self.tables[primary];
        let mut lo = 0usize;
        let mut step = DRIVE_LEVELS / 2;
        while step > 0 {
            if table[lo + step] <= t {
                lo += step;
            }
            step /= 2;
        }
        lo as u8
    }

    /// The step above `k`: how much the next drive value adds (0 at the top).
    pub fn step_above(&self, primary: usize, k: u8) -> f32 {
        let table = &self.tables[primary];
        let k = k as usize;
        if k + 1 < DRIVE_LEVELS {
            table[k + 1] - table[k]
        } else {
            0.0
        }
    }

    pub fn value(&self, primary: usize, k: u8) -> f32 {
        self.tables[primary][k as usize]
    }
}

/// A response `g(v) = v^gamma` above a linear knee below `knee_drive` (value matched),
/// the same on every primary: for tests and for rigs with no calibration yet.
pub fn gamma_with_knee_response(gamma: f64, knee_drive: f64) -> ProjectorResponse {
    let curve = |v: f64| if v < knee_drive { knee_drive.powf(gamma) * v / knee_drive } else { v.powf(gamma) };
    let table: Vec<f64> = (0..DRIVE_LEVELS).map(|k| curve(k as f64 / 255.0)).collect();
    ProjectorResponse { format_version: 1, red_rel: table.clone(), green_rel: table.clone(), blue_rel: table }
}
