//! When a V4L2 frame was exposed, and whether frames were lost: pure rules, tested
//! without a device.
//!
//! V4L2 cameras free-run: the sensor keeps exposing whether or not anyone reads, and
//! the kernel keeps filled buffers queued (and drops frames once all are full). So a
//! grab must not hand back a frame that was already waiting, or already exposing,
//! when it was asked for: its exposure began before the request (with the previous
//! scene, or the previous setting). The buffer timestamp tells when: a kernel that
//! stamps the start of exposure (`V4L2_BUF_FLAG_TSTAMP_SRC_SOE`) says it directly; one
//! that stamps the end of the frame (`_EOF`, the default) puts the start no earlier
//! than the stamp less the exposure and less one frame period (the readout bound). A
//! frame whose earliest possible start precedes the request is discarded. Without a
//! monotonic timestamp the driver counts instead: every buffer may have been filled
//! before the request and one more may have been exposing, so the first `buffers`
//! frames of a grab are discarded.
//!
//! The sequence counter is extended from the kernel's 32 bits to 64 and made to keep
//! rising across stream restarts (the kernel restarts it at 0 on `VIDIOC_STREAMON`).

use v4l::buffer::Flags;

/// What a buffer's timestamp says about its exposure, in CLOCK_MONOTONIC seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stamp {
    StartOfExposure(f64),
    EndOfFrame(f64),
    /// Not a monotonic timestamp (unknown, or copied from an output buffer).
    Unknown,
}

impl Stamp {
    pub fn from_buffer(flags: Flags, sec: i64, usec: i64) -> Self {
        let secs = sec as f64 + usec as f64 * 1e-6;
        let monotonic = (flags & Flags::TIMESTAMP_MASK).bits() == Flags::TIMESTAMP_MONOTONIC.bits();
        if !monotonic {
            Stamp::Unknown
        } else if (flags & Flags::TSTAMP_SRC_MASK).bits() == Flags::TSTAMP_SRC_SOE.bits() {
            Stamp::StartOfExposure(secs)
        } else {
            Stamp::EndOfFrame(secs)
        }
    }

    /// The device's own timestamp, where it is one.
    pub fn secs(self) -> Option<f64> {
        match self {
            Stamp::StartOfExposure(s) | Stamp::EndOfFrame(s) => Some(s),
            Stamp::Unknown => None,
        }
    }

    /// The earliest time the exposure can have begun.
    pub fn earliest_start_secs(self, exposure_secs: f64, readout_bound_secs: f64) -> Option<f64> {
        match self {
            Stamp::StartOfExposure(s) => Some(s),
            Stamp::EndOfFrame(s) => Some(s - exposure_secs - readout_bound_secs),
            Stamp::Unknown => None,
        }
    }
}

/// Whether the `index`-th frame dequeued by a grab (1-based) was exposed after the
/// request at `request_secs`.
pub fn is_fresh(stamp: Stamp, exposure_secs: f64, readout_bound_secs: f64, request_secs: f64, index: usize, buffers: usize) -> bool {
    match stamp.earliest_start_secs(exposure_secs, readout_bound_secs) {
        Some(start) => start >= request_secs,
        None => index > buffers,
    }
}

/// Whether a sequence gap before the `index`-th frame of a grab is a loss. The first
/// `buffers` frames of a grab were, or followed, a full queue, where the kernel drops
/// frames because nobody read them: that is a free-running camera between grabs, not
/// a loss. After them the kernel has had a free buffer all along, so a gap means frames
/// were lost on the way (USB bandwidth, a corrupted transfer).
pub fn gap_is_loss(missed: u64, index: usize, buffers: usize) -> bool {
    missed > 0 && index > buffers
}

/// The kernel's 32-bit sequence counter as a rising 64-bit one.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SequenceTracker {
    last_raw: Option<u32>,
    last: Option<u64>,
    base: u64,
}

impl SequenceTracker {
    /// The extended sequence number of the next frame, and how many frames the
    /// counter skipped before it. A driver that repeats its counter (some never set
    /// it) is counted by the frames it hands over.
    pub fn observe(&mut self, raw: u32) -> (u64, u64) {
        let (sequence, missed) = match (self.last_raw, self.last) {
            (Some(prev_raw), Some(prev)) => match raw.wrapping_sub(prev_raw) as u64 {
                0 => (prev + 1, 0),
                delta => (prev + delta, delta - 1),
            },
            _ => (self.base + raw as u64, 0),
        };
        self.last_raw = Some(raw);
        self.last = Some(sequence);
        (sequence, missed)
    }

    /// The stream restarted: the kernel's counter starts again, ours goes on rising.
    pub fn restart(&mut self) {
        self.base = self.last.map_or(self.base, |l| l + 1);
        self.last_raw = None;
        self.last = None;
    }
}

/// CLOCK_MONOTONIC now, the clock V4L2 stamps buffers with.
pub fn monotonic_secs() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    if rc != 0 {
        // Cannot happen on Linux (the clock exists, the pointer is valid).
        return 0.0;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_read_by_their_source_and_clock() {
        let mono = Flags::TIMESTAMP_MONOTONIC;
        assert_eq!(Stamp::from_buffer(mono | Flags::TSTAMP_SRC_SOE, 10, 500_000), Stamp::StartOfExposure(10.5));
        assert_eq!(Stamp::from_buffer(mono, 10, 250_000), Stamp::EndOfFrame(10.25));
        assert_eq!(Stamp::from_buffer(Flags::TIMESTAMP_COPY, 10, 0), Stamp::Unknown);
        assert_eq!(Stamp::from_buffer(Flags::empty(), 10, 0), Stamp::Unknown);
        assert_eq!(Stamp::Unknown.secs(), None);
    }

    #[test]
    fn a_frame_exposing_before_the_request_is_stale() {
        let request = 100.0;
        // Start of exposure stamped: exactly the rule.
        assert!(!is_fresh(Stamp::StartOfExposure(99.99), 0.01, 0.033, request, 1, 4));
        assert!(is_fresh(Stamp::StartOfExposure(100.0), 0.01, 0.033, request, 1, 4));
        // End of frame stamped: 10 ms exposure and a 33 ms readout bound before it.
        assert!(!is_fresh(Stamp::EndOfFrame(100.04), 0.01, 0.033, request, 1, 4));
        assert!(is_fresh(Stamp::EndOfFrame(100.043), 0.01, 0.033, request, 1, 4));
        assert_eq!(Stamp::EndOfFrame(100.05).earliest_start_secs(0.01, 0.03), Some(100.05 - 0.01 - 0.03));
    }

    #[test]
    fn without_timestamps_every_buffer_that_could_be_stale_is_drained() {
        for index in 1..=4 {
            assert!(!is_fresh(Stamp::Unknown, 0.01, 0.033, 100.0, index, 4), "frame {index}");
        }
        assert!(is_fresh(Stamp::Unknown, 0.01, 0.033, 100.0, 5, 4));
    }

    #[test]
    fn gaps_while_draining_a_full_queue_are_not_losses_but_later_ones_are() {
        assert!(!gap_is_loss(40, 4, 4));
        assert!(gap_is_loss(1, 5, 4));
        assert!(!gap_is_loss(0, 9, 4));
    }

    #[test]
    fn sequence_numbers_extend_past_32_bits_and_count_gaps() {
        let mut t = SequenceTracker::default();
        assert_eq!(t.observe(5), (5, 0));
        assert_eq!(t.observe(6), (6, 0));
        assert_eq!(t.observe(9), (9, 2));
        let mut w = SequenceTracker::default();
        assert_eq!(w.observe(u32::MAX), (u32::MAX as u64, 0));
        assert_eq!(w.observe(0), (u32::MAX as u64 + 1, 0), "wraps instead of going back");
        assert_eq!(w.observe(2), (u32::MAX as u64 + 3, 1));
    }

    #[test]
    fn a_restart_keeps_the_sequence_rising_and_a_repeating_counter_is_counted() {
        let mut t = SequenceTracker::default();
        t.observe(0);
        t.observe(7);
        t.restart();
        assert_eq!(t.observe(0), (8, 0), "the kernel restarts at 0; we go on");
        assert_eq!(t.observe(1), (9, 0));
        let mut stuck = SequenceTracker::default();
        assert_eq!(stuck.observe(0), (0, 0));
        assert_eq!(stuck.observe(0), (1, 0));
        assert_eq!(stuck.observe(0), (2, 0));
    }

    #[test]
    fn the_monotonic_clock_moves_forward() {
        let a = monotonic_secs();
        let b = monotonic_secs();
        assert!(a > 0.0 && b >= a);
    }
}
