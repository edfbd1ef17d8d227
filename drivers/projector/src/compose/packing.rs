//! The compose shader's buffers, packed on the CPU. The layout is the one the comment
//! at the top of `shaders/compose.wgsl` states.

use vilcap_illumination::compose::{ComposeSetup, ProbeMips, ScreenPixels};

/// The shader's "no level" (the region shows nothing in this frame).
pub const NO_LEVEL: i32 = i32::MIN;

/// Offsets in u32 words of each table in the tables buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TableOffsets {
    pub showable: u32,
    pub showable_index: u32,
    pub pow10: u32,
    pub region: u32,
    pub mip: u32,
    pub row_sr: u32,
    pub len: u32,
}

/// Buckets of the showable values' index (`showable_index`), uniform in `u = t^¼`:
/// bucket `b` holds the `t` with `⌊u·N⌋ = b` (N itself for t = 1). Uniform in `u`
/// rather than `t`, because a response's steps crowd at its dark end: there a bucket
/// of equal width in `t` would hold many steps, here it holds at most two for any
/// response whose steps grow no faster than a power 4 law's.
pub const SHOWABLE_BUCKETS: u32 = 16_384;

/// Words per bucket in `showable_index` (one `vec4<u32>` read in the shader).
pub const INDEX_WORDS: usize = 4;

/// How far past its edges (in buckets) a bucket's range of `t` is taken, so that the
/// GPU's `sqrt`, which may round differently from the CPU's, cannot put a `t` in a
/// bucket whose range misses it.
const BUCKET_MARGIN: f64 = 0.01;

/// The bucket of `t ∈ [0, 1]`, as the shader computes it (f32).
#[cfg(test)]
fn showable_bucket(t: f32) -> u32 {
    ((t.sqrt().sqrt() * SHOWABLE_BUCKETS as f32) as u32).min(SHOWABLE_BUCKETS)
}

/// Per primary, `SHOWABLE_BUCKETS + 1` entries of four words: `lo | hi << 8`, the least
/// and largest `k` with `ĝ_k ≤ t` over the bucket's `t`, then the bits of `ĝ_lo`,
/// `ĝ_lo+1` and `ĝ_lo+2` (+∞ past the table). As `ĝ` is non-decreasing, the `k` for a
/// `t` in the bucket lies in `lo ..= hi`; where `hi ≤ lo + 2` the shader has `k` and
/// `ĝ_k` from two comparisons and no search (a loop whose length varies from lane to
/// lane holds up every lane on a software rasteriser).
pub fn showable_index(setup: &ComposeSetup) -> Vec<u32> {
    let n = f64::from(SHOWABLE_BUCKETS);
    let mut out = Vec::with_capacity(3 * INDEX_WORDS * (SHOWABLE_BUCKETS as usize + 1));
    for primary in 0..3 {
        let table = &setup.showable.tables[primary];
        let shown = |k: u32| table.get(k as usize).map_or(f32::INFINITY, |v| *v).to_bits();
        for b in 0..=SHOWABLE_BUCKETS {
            let t_at = |u: f64| (u.clamp(0.0, 1.0)).powi(4);
            let t_lo = t_at((f64::from(b) - BUCKET_MARGIN) / n) as f32;
            let t_hi = t_at((f64::from(b) + 1.0 + BUCKET_MARGIN) / n) as f32;
            // f32 rounding of the ends: one f32 step outward.
            let (t_lo, t_hi) = (f32::from_bits(t_lo.to_bits().saturating_sub(u32::from(t_lo > 0.0))), f32::from_bits(t_hi.to_bits() + 1).min(1.0));
            let (lo, hi) = (u32::from(setup.showable.floor_index(primary, t_lo)), u32::from(setup.showable.floor_index(primary, t_hi)));
            out.extend([lo | hi << 8, shown(lo), shown(lo + 1), shown(lo + 2)]);
        }
    }
    out
}

/// Two vec4 per pixel: `(s(p), G(p))`, `(A(p), region bits)`.
pub fn pack_pixels(screen: &ScreenPixels) -> Vec<[f32; 4]> {
    let mut out = Vec::with_capacity(2 * screen.point_m.len());
    for i in 0..screen.point_m.len() {
        let (s, a) = (screen.point_m[i], screen.area_m2[i]);
        out.push([s[0], s[1], s[2], screen.gain[i]]);
        out.push([a[0], a[1], a[2], f32::from_bits(screen.region[i])]);
    }
    out
}

/// The per-frame part of the tables: 12 words per region, its colour matrix and the
/// frame's level for it (or [`NO_LEVEL`]).
pub fn pack_region_words(setup: &ComposeSetup, frame_levels: &[Option<i32>]) -> Vec<u32> {
    let mut words = Vec::with_capacity(12 * setup.regions.len());
    for (l, colour) in setup.regions.iter().enumerate() {
        for row in &colour.primaries_from_probe {
            words.extend(row.iter().map(|v| v.to_bits()));
        }
        let level = frame_levels.get(l).copied().flatten().unwrap_or(NO_LEVEL);
        words.push(level as u32);
        words.extend([0, 0]);
    }
    words
}

/// The tables buffer for a frame (the regions' words last): showable values, powers of ten, per-region colour and
/// frame level, the mip chain's layout and level 0's per-row texel solid angle.
pub fn pack_tables(setup: &ComposeSetup, mips: &ProbeMips, frame_levels: &[Option<i32>]) -> (Vec<u32>, TableOffsets) {
    let mut words: Vec<u32> = Vec::new();
    let showable = words.len() as u32;
    for table in &setup.showable.tables {
        words.extend(table.iter().map(|v| v.to_bits()));
    }
    // The index is read as vec4<u32>, so it starts on a 16-byte boundary.
    words.resize(words.len().next_multiple_of(INDEX_WORDS), 0);
    let showable_index_at = words.len() as u32;
    words.extend(showable_index(setup));
    let pow10 = words.len() as u32;
    // 10^L for L = level_min − 30 ..= level_min + 30, as the CPU split's f32 powers.
    for i in -30..=30 {
        words.push((10f64.powi(setup.range.min + i) as f32).to_bits());
    }
    let mip = words.len() as u32;
    let mut texel_offset = 0u32;
    for level in &mips.levels {
        words.extend([texel_offset, level.width, level.height]);
        texel_offset += level.width * level.height;
    }
    let row_sr = words.len() as u32;
    if let Some(base) = mips.levels.first() {
        for row in 0..base.height {
            words.push(vilcap_illumination::compose::row_solid_angle_sr_f32(row, base.width, base.height).to_bits());
        }
    }
    // Last, as the only part that changes from frame to frame (written on its own).
    let region = words.len() as u32;
    words.extend(pack_region_words(setup, frame_levels));
    let len = words.len() as u32;
    (words, TableOffsets { showable, showable_index: showable_index_at, pow10, region, mip, row_sr, len })
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_illumination::compose::{MipLevel, RegionColour};
    use vilcap_illumination::levels::{LevelRange, Showable};

    #[test]
    fn tables_hold_what_the_shader_reads_where_it_reads_it() {
        let setup = ComposeSetup {
            showable: Showable::gamma_with_knee(2.2, 0.06),
            range: LevelRange::new(-2, 3).unwrap(),
            regions: vec![RegionColour { primaries_from_probe: [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]] }; 2],
        };
        let mips = ProbeMips {
            levels: vec![
                MipLevel { width: 8, height: 4, rgba: vec![[0.0; 4]; 32] },
                MipLevel { width: 4, height: 2, rgba: vec![[0.0; 4]; 8] },
            ],
        };
        let (words, at) = pack_tables(&setup, &mips, &[Some(1), None]);
        assert_eq!(at.len as usize, words.len());
        assert_eq!(f32::from_bits(words[(at.showable + 255) as usize]), 1.0);
        // pow10 index L − level_min + 30: L = 0 → 1.0, L = 3 → 1000.
        assert_eq!(f32::from_bits(words[(at.pow10 + 32) as usize]), 1.0);
        assert_eq!(f32::from_bits(words[(at.pow10 + 35) as usize]), 1000.0);
        assert_eq!(f32::from_bits(words[(at.region + 4) as usize]), 5.0);
        assert_eq!(words[(at.region + 9) as usize] as i32, 1);
        assert_eq!(words[(at.region + 12 + 9) as usize] as i32, NO_LEVEL);
        assert_eq!(&words[at.mip as usize..at.mip as usize + 6], &[0, 8, 4, 32, 4, 2]);
        assert_eq!(at.region - at.row_sr, 4);
        assert_eq!(at.len - at.region, 24);
        assert_eq!(at.pow10 as usize - at.showable_index as usize, 3 * INDEX_WORDS * (SHOWABLE_BUCKETS as usize + 1));
    }

    /// The shader's bucketed search, written out: it finds what the binary search
    /// finds, for every t a split can ask about, on a curve with a flat low end.
    #[test]
    fn the_bucketed_index_finds_what_the_binary_search_finds() {
        let setup = ComposeSetup {
            showable: Showable::gamma_with_knee(2.2, 0.06),
            range: LevelRange::new(0, 0).unwrap(),
            regions: vec![],
        };
        let index = showable_index(&setup);
        let n = SHOWABLE_BUCKETS;
        let mut searched = 0usize;
        for primary in 0..3usize {
            let table = &setup.showable.tables[primary];
            let entry = |b: u32| {
                let at = INDEX_WORDS * (primary * (n as usize + 1) + b as usize);
                (index[at] & 0xFF, index[at] >> 8, [1, 2, 3].map(|i| f32::from_bits(index[at + i])))
            };
            let mut ts: Vec<f32> = (0..=200_000).map(|i| i as f32 / 200_000.0).collect();
            // The dark end, where the steps crowd, log-spaced.
            ts.extend((0..=20_000).map(|i| 10f32.powf(-7.0 + 7.0 * i as f32 / 20_000.0)));
            ts.extend(table.iter().copied());
            ts.extend(table.iter().map(|v| f32::from_bits(v.to_bits().saturating_sub(1))));
            for t in ts.into_iter().filter(|t| (0.0..=1.0).contains(t)) {
                let b = showable_bucket(t);
                let (mut lo, mut hi, shown) = entry(b);
                assert_eq!(shown[0], table[lo as usize], "bucket {b}: the stored ĝ_lo");
                let want = setup.showable.floor_index(primary, t);
                if hi <= lo + 2 {
                    // The shader's two comparisons.
                    let k = lo + u32::from(shown[1] <= t) + u32::from(shown[2] <= t);
                    assert_eq!(k as u8, want, "primary {primary}, t = {t}");
                    assert_eq!(table[k as usize], [shown[0], shown[1], shown[2]][(k - lo) as usize]);
                    continue;
                }
                searched += 1;
                while lo < hi {
                    let mid = (lo + hi + 1) / 2;
                    if table[mid as usize] <= t {
                        lo = mid;
                    } else {
                        hi = mid - 1;
                    }
                }
                assert_eq!(lo as u8, want, "primary {primary}, t = {t}");
            }
        }
        // On a gamma curve with a knee no bucket needs a search.
        assert_eq!(searched, 0, "{searched} of the lookups searched");
    }
}
