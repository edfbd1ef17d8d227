//! Deterministic noise: a generator per draw site, seeded from the run seed, a name
//! and the clock time of the draw, never from a stream, so a resumed dry run draws
//! exactly what the uninterrupted one drew.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// FNV-1a over the parts: small, stable across platforms and releases.
pub fn seed_for(run_seed: u64, site: &str, clock_nanos: u64) -> u64 {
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

pub fn rng_for(run_seed: u64, site: &str, clock_nanos: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed_for(run_seed, site, clock_nanos))
}
