//! Where an exposure's randomness comes from. As in the plain simulator (`vilcap-sim`'s
//! `noise.rs`), a frame is a function of the run seed, a site name and the exposure's
//! clock time, never of a stream of earlier draws, so a resumed run redraws exactly what
//! the uninterrupted one drew. Within a frame, each block of rows has its own generator,
//! so the rows can be shared among threads without changing a single draw.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The seed of one exposure: FNV-1a over the run seed, the site (the camera's name) and
/// the exposure's start in clock nanoseconds. The same function as the plain simulator's
/// `seed_for`, so both derive seeds the same way.
pub fn exposure_seed(run_seed: u64, site: &str, clock_nanos: u64) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(&run_seed.to_le_bytes());
    eat(site.as_bytes());
    eat(&clock_nanos.to_le_bytes());
    h
}

/// The generator of one block of rows: the exposure's seed as the ChaCha key and the
/// block index as its stream. Streams of one key never overlap (each has 2^64 blocks of
/// output), which a hash of seed and index would only make unlikely.
pub fn block_rng(seed: u64, block_index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(block_index);
    rng
}
