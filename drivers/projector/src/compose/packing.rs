//! The compose shader's buffers, packed on the CPU. The layout is the one the comment
//! at the top of `shaders/compose.wgsl` states.

use vilcap_illumination::compose::{ComposeSetup, ProbeMips, ScreenPixels};

/// The shader's "no level" (the region shows nothing in this frame).
pub const NO_LEVEL: i32 = i32::MIN;

/// Offsets in u32 words of each table in the tables buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TableOffsets {
    pub showable: u32,
    pub pow10: u32,
    pub region: u32,
    pub mip: u32,
    pub row_sr: u32,
    pub len: u32,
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

/// The tables buffer for a frame: showable values, powers of ten, per-region colour and
/// frame level, the mip chain's layout and level 0's per-row texel solid angle.
pub fn pack_tables(setup: &ComposeSetup, mips: &ProbeMips, frame_levels: &[Option<i32>]) -> (Vec<u32>, TableOffsets) {
    let mut words: Vec<u32> = Vec::new();
    let showable = words.len() as u32;
    for table in &setup.showable.tables {
        words.extend(table.iter().map(|v| v.to_bits()));
    }
    let pow10 = words.len() as u32;
    // 10^L for L = level_min − 30 ..= level_min + 30, as the CPU split's f32 powers.
    for i in -30..=30 {
        words.push((10f64.powi(setup.range.min + i) as f32).to_bits());
    }
    let region = words.len() as u32;
    for (l, colour) in setup.regions.iter().enumerate() {
        for row in &colour.primaries_from_probe {
            words.extend(row.iter().map(|v| v.to_bits()));
        }
        let level = frame_levels.get(l).copied().flatten().unwrap_or(NO_LEVEL);
        words.push(level as u32);
        words.extend([0, 0]);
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
    let len = words.len() as u32;
    (words, TableOffsets { showable, pow10, region, mip, row_sr, len })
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
        assert_eq!(at.len - at.row_sr, 4);
    }
}
