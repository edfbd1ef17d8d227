//! Where an exposure's randomness comes from. As in the plain simulator (`vilcap-sim`'s
//! `noise.rs`), a frame is a function of the run seed, a site name and the exposure's
//! clock time, never of a stream of earlier draws, so a resumed run redraws exactly what
//! the uninterrupted one drew. Within a frame, each block of rows has its own generator,
//! so the rows can be shared among threads without changing a single draw.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The seed of one exposure: the run seed, the site (the camera's name) and the
/// exposure's start in clock nanoseconds, derived as the plain simulator derives it.
pub fn exposure_seed(run_seed: u64, site: &str, clock_nanos: u64) -> u64 {
    vilcap_api::noise_seed(run_seed, site, clock_nanos)
}

/// The generator of one block of rows: the exposure's seed as the ChaCha key and the
/// block index as its stream. Streams of one key never overlap (each has 2^64 blocks of
/// output), which a hash of seed and index would only make unlikely.
pub fn block_rng(seed: u64, block_index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(block_index);
    rng
}
