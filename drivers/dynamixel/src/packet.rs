//! Protocol 2.0 packets: `FF FF FD 00 | ID | LEN_L LEN_H | INST | params | CRC_L CRC_H`.
//! LEN counts the (stuffed) bytes after itself, CRC included. A status packet is the
//! same frame with instruction 0x55 and an error byte before its parameters.

use crate::crc::crc16;
use crate::stuffing::{stuff, unstuff};
use thiserror::Error;

pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
pub const BROADCAST_ID: u8 = 0xFE;

/// Instruction bytes (the optional ones are listed for the simulator's refusals).
pub mod inst {
    pub const PING: u8 = 0x01;
    pub const READ: u8 = 0x02;
    pub const WRITE: u8 = 0x03;
    pub const REG_WRITE: u8 = 0x04;
    pub const ACTION: u8 = 0x05;
    pub const REBOOT: u8 = 0x08;
    pub const STATUS: u8 = 0x55;
    pub const SYNC_READ: u8 = 0x82;
    pub const SYNC_WRITE: u8 = 0x83;
}

/// One decoded frame, stuffing removed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    pub id: u8,
    pub instruction: u8,
    pub params: Vec<u8>,
}

impl Packet {
    pub fn new(id: u8, instruction: u8, params: Vec<u8>) -> Self {
        Packet { id, instruction, params }
    }

    /// The bytes on the wire.
    pub fn encode(&self) -> Vec<u8> {
        let mut body = Vec::with_capacity(1 + self.params.len());
        body.push(self.instruction);
        body.extend_from_slice(&self.params);
        let body = stuff(&body);
        let len = (body.len() + 2) as u16;
        let mut out = Vec::with_capacity(7 + body.len() + 2);
        out.extend_from_slice(&HEADER);
        out.push(self.id);
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&body);
        let crc = crc16(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }
}

/// Why bytes that started like a packet are not one.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeError {
    #[error("CRC mismatch: packet says {received:#06X}, bytes give {computed:#06X}")]
    Crc { received: u16, computed: u16 },
    #[error("length field {0} is too small for a packet")]
    BadLength(u16),
}

/// Decode one complete frame (`bytes` starts with the header and holds exactly one
/// packet). Used by the streaming decoder once it has the whole frame.
pub(crate) fn decode_frame(bytes: &[u8]) -> Result<Packet, DecodeError> {
    let len = u16::from_le_bytes([bytes[5], bytes[6]]);
    let end = bytes.len() - 2;
    let received = u16::from_le_bytes([bytes[end], bytes[end + 1]]);
    let computed = crc16(&bytes[..end]);
    if received != computed {
        return Err(DecodeError::Crc { received, computed });
    }
    if len < 3 {
        return Err(DecodeError::BadLength(len));
    }
    let body = unstuff(&bytes[7..end]);
    Ok(Packet { id: bytes[4], instruction: body[0], params: body[1..].to_vec() })
}

// Instruction packets, parameters little-endian as the protocol defines.

pub fn ping(id: u8) -> Packet {
    Packet::new(id, inst::PING, vec![])
}

pub fn read(id: u8, address: u16, length: u16) -> Packet {
    let mut p = address.to_le_bytes().to_vec();
    p.extend_from_slice(&length.to_le_bytes());
    Packet::new(id, inst::READ, p)
}

pub fn write(id: u8, address: u16, data: &[u8]) -> Packet {
    let mut p = address.to_le_bytes().to_vec();
    p.extend_from_slice(data);
    Packet::new(id, inst::WRITE, p)
}

/// One read of the same registers from several servos; each answers in ID order.
pub fn sync_read(address: u16, length: u16, ids: &[u8]) -> Packet {
    let mut p = address.to_le_bytes().to_vec();
    p.extend_from_slice(&length.to_le_bytes());
    p.extend_from_slice(ids);
    Packet::new(BROADCAST_ID, inst::SYNC_READ, p)
}

/// One write of the same registers on several servos, each with its own data of
/// `length` bytes. No servo answers.
pub fn sync_write(address: u16, length: u16, data: &[(u8, Vec<u8>)]) -> Packet {
    let mut p = address.to_le_bytes().to_vec();
    p.extend_from_slice(&length.to_le_bytes());
    for (id, bytes) in data {
        p.push(*id);
        p.extend_from_slice(bytes);
    }
    Packet::new(BROADCAST_ID, inst::SYNC_WRITE, p)
}

/// The error numbers of a status packet's low seven bits (one number, not flags).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    ResultFail,
    Instruction,
    Crc,
    DataRange,
    DataLength,
    DataLimit,
    Access,
    Unknown(u8),
}

impl ErrorKind {
    pub fn from_code(code: u8) -> Option<ErrorKind> {
        Some(match code {
            0 => return None,
            1 => ErrorKind::ResultFail,
            2 => ErrorKind::Instruction,
            3 => ErrorKind::Crc,
            4 => ErrorKind::DataRange,
            5 => ErrorKind::DataLength,
            6 => ErrorKind::DataLimit,
            7 => ErrorKind::Access,
            other => ErrorKind::Unknown(other),
        })
    }
    pub fn code(self) -> u8 {
        match self {
            ErrorKind::ResultFail => 1,
            ErrorKind::Instruction => 2,
            ErrorKind::Crc => 3,
            ErrorKind::DataRange => 4,
            ErrorKind::DataLength => 5,
            ErrorKind::DataLimit => 6,
            ErrorKind::Access => 7,
            ErrorKind::Unknown(c) => c,
        }
    }
    pub fn describe(self) -> &'static str {
        match self {
            ErrorKind::ResultFail => "result fail: the instruction could not be processed",
            ErrorKind::Instruction => "instruction error: undefined instruction, or ACTION without REG_WRITE",
            ErrorKind::Crc => "CRC error: the servo received a corrupted packet",
            ErrorKind::DataRange => "data range error: address or length outside the control table",
            ErrorKind::DataLength => "data length error: too short for the register",
            ErrorKind::DataLimit => "data limit error: value outside the register's limits",
            ErrorKind::Access => "access error: read-only register, or EEPROM written with torque on",
            ErrorKind::Unknown(_) => "unknown error number",
        }
    }
}

/// The status error byte: bit 7 is the hardware alert (details at address 70).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatusError {
    pub hardware_alert: bool,
    pub kind: Option<ErrorKind>,
}

impl StatusError {
    pub fn from_byte(b: u8) -> Self {
        StatusError { hardware_alert: b & 0x80 != 0, kind: ErrorKind::from_code(b & 0x7F) }
    }
    pub fn to_byte(self) -> u8 {
        (if self.hardware_alert { 0x80 } else { 0 }) | self.kind.map_or(0, ErrorKind::code)
    }
}

/// A servo's answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StatusPacket {
    pub id: u8,
    pub error: StatusError,
    pub params: Vec<u8>,
}

impl StatusPacket {
    pub fn new(id: u8, error: StatusError, params: Vec<u8>) -> Self {
        StatusPacket { id, error, params }
    }
    /// `None` if `packet` is not a status packet (an instruction, an echo).
    pub fn from_packet(packet: &Packet) -> Option<StatusPacket> {
        if packet.instruction != inst::STATUS || packet.params.is_empty() {
            return None;
        }
        Some(StatusPacket { id: packet.id, error: StatusError::from_byte(packet.params[0]), params: packet.params[1..].to_vec() })
    }
    pub fn to_packet(&self) -> Packet {
        let mut p = vec![self.error.to_byte()];
        p.extend_from_slice(&self.params);
        Packet::new(self.id, inst::STATUS, p)
    }
    pub fn encode(&self) -> Vec<u8> {
        self.to_packet().encode()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decoder::Decoder;
    use proptest::prelude::*;

    fn hex(s: &str) -> Vec<u8> {
        s.split_whitespace().map(|b| u8::from_str_radix(b, 16).expect("test vector")).collect()
    }

    fn decode_one(bytes: &[u8]) -> Packet {
        let mut d = Decoder::new();
        d.push(bytes);
        d.next_packet().expect("a whole packet").expect("a valid packet")
    }

    #[test]
    fn instruction_packets_match_the_official_sdk_byte_for_byte() {
        let cases: [(Packet, &str); 7] = [
            (ping(1), "FF FF FD 00 01 03 00 01 19 4E"),
            (write(1, 116, &2048u32.to_le_bytes()), "FF FF FD 00 01 09 00 03 74 00 00 08 00 00 42 89"),
            (write(1, 116, &512u32.to_le_bytes()), "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
            (write(1, 64, &[1]), "FF FF FD 00 01 06 00 03 40 00 01 DB 66"),
            (read(1, 132, 4), "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
            (
                sync_write(116, 4, &[(1, 2048u32.to_le_bytes().to_vec()), (2, 1024u32.to_le_bytes().to_vec())]),
                "FF FF FD 00 FE 11 00 83 74 00 04 00 01 00 08 00 00 02 00 04 00 00 98 4C",
            ),
            (sync_read(132, 4, &[1, 2]), "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"),
        ];
        for (packet, wire) in cases {
            assert_eq!(packet.encode(), hex(wire), "{packet:?}");
            assert_eq!(decode_one(&hex(wire)), packet, "decoding {wire}");
        }
    }

    #[test]
    fn status_packets_match_the_official_sdk_byte_for_byte() {
        let ack = StatusPacket::new(1, StatusError::from_byte(0), vec![]);
        assert_eq!(ack.encode(), hex("FF FF FD 00 01 04 00 55 00 A1 0C"));
        // Ping reply: model 1030 (0x0406), firmware 38 (0x26).
        let pong = StatusPacket::new(1, StatusError::from_byte(0), vec![0x06, 0x04, 0x26]);
        let wire = hex("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D");
        assert_eq!(pong.encode(), wire);
        assert_eq!(StatusPacket::from_packet(&decode_one(&wire)), Some(pong));
    }

    #[test]
    fn a_write_containing_the_header_is_stuffed() {
        let wire = hex("FF FF FD 00 01 0A 00 03 74 00 FF FF FD FD 00 21 E7");
        let packet = write(1, 116, &[0xFF, 0xFF, 0xFD, 0x00]);
        assert_eq!(packet.encode(), wire);
        assert_eq!(decode_one(&wire), packet);
    }

    #[test]
    fn the_error_byte_splits_into_alert_and_one_error_number() {
        let e = StatusError::from_byte(0x86);
        assert!(e.hardware_alert);
        assert_eq!(e.kind, Some(ErrorKind::DataLimit));
        assert_eq!(e.to_byte(), 0x86);
        let alert_only = StatusError::from_byte(0x80);
        assert_eq!((alert_only.hardware_alert, alert_only.kind), (true, None));
        let codes: Vec<u8> = (1..=7).map(|c| ErrorKind::from_code(c).map_or(0, ErrorKind::code)).collect();
        assert_eq!(codes, [1, 2, 3, 4, 5, 6, 7]);
        assert_eq!(ErrorKind::from_code(7), Some(ErrorKind::Access));
    }

    proptest! {
        #[test]
        fn encode_then_decode_round_trips(
            id in any::<u8>(),
            instruction in any::<u8>(),
            params in prop::collection::vec(prop_oneof![Just(0xFFu8), Just(0xFD), Just(0x00), any::<u8>()], 0..80),
        ) {
            let packet = Packet::new(id, instruction, params);
            let wire = packet.encode();
            let len = u16::from_le_bytes([wire[5], wire[6]]) as usize;
            prop_assert_eq!(len, wire.len() - 7, "LEN counts the stuffed bytes and the CRC");
            prop_assert_eq!(decode_one(&wire), packet);
        }
    }
}
