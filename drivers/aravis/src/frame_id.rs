//! The device's frame counter as a sequence number that only grows.
//!
//! GigE Vision 1.x stream packets carry a 16-bit block id that runs 1..=65535 and
//! then starts again at 1 (0 is reserved); at a few frames a second a long capture
//! passes that. Extended (64-bit) ids never wrap. Unwrapping keeps `sequence_number`
//! the device's own counter while it still increases across the wrap.

const BLOCK_ID_MAX: u64 = 0xFFFF;

#[derive(Debug, Default, Clone)]
pub(crate) struct FrameIdUnwrapper {
    last_raw: Option<u64>,
    /// Ids added for each 16-bit wrap seen so far.
    offset: u64,
}

impl FrameIdUnwrapper {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    pub(crate) fn unwrap(&mut self, raw: u64) -> u64 {
        if let Some(last) = self.last_raw {
            // A big step backwards from the top of the 16-bit range is a wrap; a small
            // one (a stray late frame) is not.
            if last <= BLOCK_ID_MAX && raw < last && last - raw > BLOCK_ID_MAX / 2 {
                self.offset += BLOCK_ID_MAX;
            }
        }
        self.last_raw = Some(raw);
        self.offset + raw
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_pass_through_until_the_16_bit_counter_wraps() {
        let mut u = FrameIdUnwrapper::new();
        assert_eq!(u.unwrap(1), 1);
        assert_eq!(u.unwrap(2), 2);
        assert_eq!(u.unwrap(65534), 65534);
        assert_eq!(u.unwrap(65535), 65535);
        // 65535 is followed by 1 (0 is reserved): one step on.
        assert_eq!(u.unwrap(1), 65536);
        assert_eq!(u.unwrap(2), 65537);
    }

    #[test]
    fn a_lost_frame_across_the_wrap_still_increases() {
        let mut u = FrameIdUnwrapper::new();
        u.unwrap(65530);
        assert_eq!(u.unwrap(3), 65538);
    }

    #[test]
    fn extended_ids_never_wrap() {
        let mut u = FrameIdUnwrapper::new();
        assert_eq!(u.unwrap(1 << 40), 1 << 40);
        assert_eq!(u.unwrap((1 << 40) + 1), (1 << 40) + 1);
    }
}
