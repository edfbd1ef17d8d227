//! Where simulated randomness comes from: a seed per draw site, from the run seed, a
//! site name (a camera) and the clock time of the draw — never from a stream of earlier
//! draws — so a resumed dry run redraws exactly what the uninterrupted one drew. One
//! function, so the plain simulators and the twin derive seeds the same way.

/// FNV-1a over the run seed, the site and the clock nanoseconds: small, and stable
/// across platforms and releases.
pub fn noise_seed(run_seed: u64, site: &str, clock_nanos: u64) -> u64 {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_part_changes_the_seed_and_the_same_parts_give_the_same_seed() {
        let s = noise_seed(7, "cam0", 1_000);
        assert_eq!(s, noise_seed(7, "cam0", 1_000));
        assert_ne!(s, noise_seed(8, "cam0", 1_000));
        assert_ne!(s, noise_seed(7, "cam1", 1_000));
        assert_ne!(s, noise_seed(7, "cam0", 1_001));
    }
}
