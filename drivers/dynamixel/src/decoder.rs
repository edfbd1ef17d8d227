//! Finds packets in a byte stream: skips garbage before a header, waits for a frame
//! to be complete, and after a bad frame resumes the search one byte further on
//! (a header-looking run inside garbage must not swallow the real reply behind it).

use crate::packet::{decode_frame, DecodeError, Packet, HEADER};

/// Longest LEN accepted. The X-series control table is 147 bytes; a sync read of it
/// for a few servos stays far below this. A larger LEN is garbage, not a packet.
pub const MAX_LEN: usize = 1024;

#[derive(Debug, Default)]
pub struct Decoder {
    buf: Vec<u8>,
}

impl Decoder {
    pub fn new() -> Self {
        Decoder { buf: Vec::new() }
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Forget everything buffered (the driver does this with each new request).
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Bytes buffered and not yet consumed.
    pub fn pending(&self) -> &[u8] {
        &self.buf
    }

    /// The next packet, an error for a frame that failed its checks, or `None` when
    /// more bytes are needed.
    pub fn next_packet(&mut self) -> Option<Result<Packet, DecodeError>> {
        loop {
            let start = match self.buf.windows(HEADER.len()).position(|w| w == HEADER) {
                Some(start) => start,
                None => {
                    // Keep a tail that may be the start of a header split across reads.
                    let keep = self.buf.len().min(HEADER.len() - 1);
                    self.buf.drain(..self.buf.len() - keep);
                    return None;
                }
            };
            self.buf.drain(..start);
            if self.buf.len() < 7 {
                return None;
            }
            let len = u16::from_le_bytes([self.buf[5], self.buf[6]]) as usize;
            if !(3..=MAX_LEN).contains(&len) {
                // Not a real header: look again from the next byte.
                self.buf.drain(..1);
                continue;
            }
            let total = 7 + len;
            if self.buf.len() < total {
                return None;
            }
            let result = decode_frame(&self.buf[..total]);
            let consumed = if result.is_ok() { total } else { 1 };
            self.buf.drain(..consumed);
            return Some(result);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::packet::{ping, read};

    #[test]
    fn finds_a_packet_after_garbage_and_across_split_reads() {
        let wire = read(1, 132, 4).encode();
        let mut d = Decoder::new();
        d.push(&[0x00, 0xFF, 0x13, 0xFF, 0xFF, 0xFD, 0x42, 0xFF]);
        assert_eq!(d.next_packet(), None, "garbage alone is no packet");
        d.push(&wire[..5]);
        assert_eq!(d.next_packet(), None, "half a packet waits for the rest");
        d.push(&wire[5..]);
        assert_eq!(d.next_packet(), Some(Ok(read(1, 132, 4))));
        assert_eq!(d.next_packet(), None);
    }

    #[test]
    fn a_corrupted_frame_is_reported_and_the_next_one_still_found() {
        let mut bad = ping(1).encode();
        let last = bad.len() - 1;
        bad[last] ^= 0x55;
        let mut d = Decoder::new();
        d.push(&bad);
        d.push(&ping(2).encode());
        assert!(matches!(d.next_packet(), Some(Err(DecodeError::Crc { .. }))));
        assert_eq!(d.next_packet(), Some(Ok(ping(2))));
    }

    #[test]
    fn an_absurd_length_is_skipped_as_garbage() {
        let mut d = Decoder::new();
        d.push(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xFF, 0xFF]);
        d.push(&ping(3).encode());
        assert_eq!(d.next_packet(), Some(Ok(ping(3))));
    }
}
