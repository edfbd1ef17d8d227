//! Deterministic noise: a generator per draw site, seeded by `vilcap_api::noise_seed`
//! (run seed, site, clock time), so a resumed dry run draws exactly what the
//! uninterrupted one drew.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vilcap_api::noise_seed;

pub fn rng_for(run_seed: u64, site: &str, clock_nanos: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(noise_seed(run_seed, site, clock_nanos))
}
