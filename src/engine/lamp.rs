//! Tracking the projector lamp's drift with the frame code's witness card: its lit
//! cells are lit at one drive value in every frame, so their rate in the same pattern
//! from pose to pose follows the lamp alone. Each pose's result `H` is divided by the
//! lamp's brightness relative to the run's first pose, so a lamp that dims over a long
//! capture (or was still warming) does not dim the later poses.
//!
//! The pose's reference is its frame of the pattern with the shortest exposure (the
//! least likely to clip the card); a card with a clipped pixel in a lit cell gives no
//! rate, and that pose is not corrected.

use vilcap_api::{cell_core_samples, Frame};

use super::frame_sync::FrameSync;

/// Per cell of `camera`'s witness card in `frame`: the rate (counts per second above
/// the pedestal) of its core where the frame's code lights it and no sample there
/// reaches `saturation_counts`; `None` for dark or clipped cells. `None` in all where
/// the card is outside the frame.
pub fn card_cell_rates(sync: &FrameSync, camera: &str, frame: &Frame, roi_origin: (u32, u32), frame_code: u64, saturation_counts: u16) -> Option<Vec<Option<f64>>> {
    let view = sync.views.get(camera)?;
    if frame.meta.exposure_secs <= 0.0 {
        return None;
    }
    let drives = sync.layout.cell_drives(frame_code);
    let mut rates = Vec::with_capacity(view.cells.len());
    for (cell, drive) in view.cells.iter().zip(drives) {
        let core = cell_core_samples(frame, cell, roi_origin).ok()?;
        let rate = (core.mean - frame.meta.pedestal_counts) / frame.meta.exposure_secs;
        rates.push((drive > 0.0 && core.max < saturation_counts && rate > 0.0).then_some(rate));
    }
    Some(rates)
}

/// The lamp's reference for one camera: each card cell's rate at the run's reference
/// brightness. Which cells a frame lights follows its code, and the lens darkens the
/// card unevenly, so cells are compared only with themselves: a pose's factor is the
/// mean of `rate / reference` over the cells lit now whose reference is known, and a cell
/// lit for the first time gets `rate / factor` as its reference. The run's first pose
/// with a card sets the brightness every later pose is corrected to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LampTracker {
    reference: Vec<Option<f64>>,
}

impl LampTracker {
    /// This pose's lamp factor from its card's cell rates; `None` where no lit cell has
    /// a reference yet (nothing to compare with: the pose is not corrected).
    pub fn factor(&mut self, rates: &[Option<f64>]) -> Option<f64> {
        if self.reference.len() != rates.len() {
            if self.reference.iter().any(Option::is_some) {
                return None;
            }
            self.reference = vec![None; rates.len()];
        }
        let first = self.reference.iter().all(Option::is_none);
        let (mut sum, mut n) = (0.0, 0usize);
        for (rate, reference) in rates.iter().zip(&self.reference) {
            if let (Some(r), Some(q)) = (rate, reference) {
                sum += r / q;
                n += 1;
            }
        }
        let factor = if first {
            rates.iter().any(Option::is_some).then_some(1.0)?
        } else if n > 0 {
            sum / n as f64
        } else {
            return None;
        };
        for (rate, reference) in rates.iter().zip(self.reference.iter_mut()) {
            if let (Some(r), None) = (rate, &reference) {
                *reference = Some(r / factor);
            }
        }
        Some(factor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_compared_with_themselves_across_poses() {
        // Cell gains 1, 0.9, 0.8, 0.7 (the lens's fall-off); the lamp at 1, then 1.1.
        let gain = [1.0, 0.9, 0.8, 0.7];
        let seen = |lamp: f64, lit: [bool; 4]| -> Vec<Option<f64>> { (0..4).map(|i| lit[i].then_some(100.0 * gain[i] * lamp)).collect() };
        let mut t = LampTracker::default();
        assert_eq!(t.factor(&seen(1.0, [true, false, true, false])), Some(1.0));
        // Other cells lit too: only the shared one tells the lamp; the new one learns.
        let f = t.factor(&seen(1.1, [false, true, true, false])).unwrap();
        assert!((f - 1.1).abs() < 1e-12, "{f}");
        let f = t.factor(&seen(1.1, [false, true, false, true])).unwrap();
        assert!((f - 1.1).abs() < 1e-12, "cell 1 learned at pose 2: {f}");
        // No lit cell with a reference: no factor.
        let mut u = LampTracker::default();
        u.factor(&seen(1.0, [true, false, false, false]));
        assert_eq!(u.factor(&seen(1.0, [false, false, false, true])), None);
        assert_eq!(LampTracker::default().factor(&[None, None]), None);
    }
}
