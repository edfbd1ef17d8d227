//! splitmix64: the one counter-based hash behind the twin's deterministic choices
//! (sub-pixel positions, screen textures, jitter), so a value depends on its index
//! alone, never on a stream of earlier draws or on the thread that draws it.

pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A hash → [0, 1), from its top 53 bits.
pub fn unit_from_hash(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}
