//! Byte stuffing: the header `FF FF FD` must never appear inside a packet body, so
//! the sender inserts an `FD` after every `FF FF FD` from the instruction byte on and
//! the receiver removes it. LEN and CRC are computed over the stuffed bytes.

const PATTERN: [u8; 3] = [0xFF, 0xFF, 0xFD];

/// Stuff a body (instruction byte and parameters).
pub fn stuff(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len() + body.len() / 3);
    for (i, &b) in body.iter().enumerate() {
        out.push(b);
        // Detect on the original bytes: an inserted FD cannot start a new pattern.
        if i >= 2 && body[i - 2..=i] == PATTERN {
            out.push(0xFD);
        }
    }
    out
}

/// Remove stuffing from a received body.
pub fn unstuff(stuffed: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(stuffed.len());
    let mut i = 0;
    while i < stuffed.len() {
        out.push(stuffed[i]);
        let after_pattern = i >= 2 && stuffed[i - 2..=i] == PATTERN;
        // Skip the FD that follows a pattern; the byte after the skipped one cannot
        // complete a pattern with it, because it is FD preceded by FD.
        i += if after_pattern && stuffed.get(i + 1) == Some(&0xFD) { 2 } else { 1 };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn inserts_fd_after_each_pattern_and_removes_it_again() {
        let body = [0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00];
        let stuffed = stuff(&body);
        assert_eq!(stuffed, [0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0xFD, 0x00]);
        assert_eq!(unstuff(&stuffed), body);
        let twice = [0xFF, 0xFF, 0xFD, 0xFF, 0xFF, 0xFD];
        assert_eq!(stuff(&twice), [0xFF, 0xFF, 0xFD, 0xFD, 0xFF, 0xFF, 0xFD, 0xFD]);
        // An FD that was already there after a pattern survives the round trip.
        let fd_after = [0xFF, 0xFF, 0xFD, 0xFD, 0xFD];
        assert_eq!(unstuff(&stuff(&fd_after)), fd_after);
    }

    fn body_strategy() -> impl Strategy<Value = Vec<u8>> {
        // Mostly the pattern's own bytes, so patterns and near-patterns are frequent.
        prop::collection::vec(prop_oneof![Just(0xFFu8), Just(0xFD), Just(0x00), any::<u8>()], 0..64)
    }

    proptest! {
        #[test]
        fn stuffing_round_trips_and_leaves_no_bare_header(body in body_strategy()) {
            let stuffed = stuff(&body);
            prop_assert_eq!(unstuff(&stuffed), body);
            for w in stuffed.windows(4) {
                prop_assert!(!(w[..3] == PATTERN && w[3] != 0xFD), "bare header in {:02X?}", stuffed);
            }
        }
    }
}
