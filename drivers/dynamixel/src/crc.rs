//! The CRC-16 of Protocol 2.0: polynomial 0x8005, initial value 0, no reflection
//! (CRC-16/BUYPASS). Bitwise, not table-driven: packets are tens of bytes, and eight
//! lines are easier to check against the spec than a 256-entry table.

/// CRC over `bytes` (the packet from its first `FF` up to, not including, the CRC).
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0;
    for &b in bytes {
        crc ^= (b as u16) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 { (crc << 1) ^ 0x8005 } else { crc << 1 };
        }
    }
    crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_sdk_ping_and_the_standard_check_value() {
        // Ping of ID 1 as the official SDK sends it ends in CRC 0x4E19 (LE: 19 4E).
        assert_eq!(crc16(&[0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01]), 0x4E19);
        // The catalogued check value of CRC-16/BUYPASS over "123456789".
        assert_eq!(crc16(b"123456789"), 0xFEE8);
    }
}
