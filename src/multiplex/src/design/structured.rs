//! The structured designs image-formation.md names.

use super::{Design, DesignError, DesignFrame};
use crate::s_matrix::s_matrix;
use crate::unknowns::UnknownSpace;

/// The seed's block S-matrix scheme (seed §5.4.3, with the indexing of
/// image-formation.md): with `h` levels and an S-matrix `S` of order `m`, frame
/// `(b, k)`, `b = 0..h`, `k = 0..m`, lights local region `l` at level index
/// `(b + l) mod h` wherever `S[k, l] = 1`. For each `b` the frames `k` are an S-matrix
/// over the unknowns `(l, (b + l) mod h)`, so every unknown is demultiplexed.
///
/// Regions beyond one block: consecutive groups of `m` (regions `0..m`, `m..2m`, …),
/// each with frames of its own (two groups in one frame would light identical codes and
/// could not be told apart). A last, partial group uses the first columns of `S`; a
/// frame that would light none of them is left out (it would only be a black frame).
pub fn seed_s_matrix_design(
    space: &UnknownSpace,
    order_m: usize,
    exposure_secs: f64,
) -> Result<Design, DesignError> {
    let s = s_matrix(order_m)?;
    let levels: Vec<i32> = space.levels().collect();
    let h = levels.len();
    let regions = space.region_count();
    let mut frames = Vec::new();
    for group_start in (0..regions).step_by(order_m) {
        let group_size = order_m.min(regions - group_start);
        for b in 0..h {
            for k in 0..order_m {
                let mut level_of_region = vec![None; regions];
                for l in 0..group_size {
                    if s.entries[(k, l)] == 1 {
                        level_of_region[group_start + l] = Some(levels[(b + l) % h]);
                    }
                }
                let frame = DesignFrame {
                    level_of_region,
                    exposure_secs,
                };
                if !frame.is_black() {
                    frames.push(frame);
                }
            }
        }
    }
    let design = Design {
        name: format!("seed S-matrix m={order_m} ({})", s.construction),
        frames,
    };
    design.validate(space)?;
    Ok(design)
}

/// One frame per (group, level), lighting every region of the group at that level.
/// Groups must be non-empty, disjoint and name regions of the space; regions in no group
/// are never lit.
pub fn grouped_per_level_design(
    name: &str,
    space: &UnknownSpace,
    groups: &[Vec<usize>],
    exposure_secs: f64,
) -> Result<Design, DesignError> {
    let mut seen = vec![false; space.region_count()];
    for (g, group) in groups.iter().enumerate() {
        if group.is_empty() {
            return Err(DesignError::BadGroups {
                reason: format!("group {g} is empty"),
            });
        }
        for &region in group {
            match seen.get_mut(region) {
                None => {
                    return Err(DesignError::BadGroups {
                        reason: format!(
                            "group {g} names region {region} of {}",
                            space.region_count()
                        ),
                    })
                }
                Some(true) => {
                    return Err(DesignError::BadGroups {
                        reason: format!("region {region} is in two groups"),
                    })
                }
                Some(flag) => *flag = true,
            }
        }
    }
    let frames = groups
        .iter()
        .flat_map(|group| {
            space.levels().map(move |level| {
                let mut level_of_region = vec![None; space.region_count()];
                for &region in group {
                    level_of_region[region] = Some(level);
                }
                DesignFrame {
                    level_of_region,
                    exposure_secs,
                }
            })
        })
        .collect();
    let design = Design {
        name: name.to_string(),
        frames,
    };
    design.validate(space)?;
    Ok(design)
}

/// Frame `L` lights every region at level `L`. It can make `H` only when every region
/// has the same full scale `S_l` (else use `regions_grouped_by_full_scale`).
pub fn all_regions_per_level_design(
    space: &UnknownSpace,
    exposure_secs: f64,
) -> Result<Design, DesignError> {
    let all: Vec<usize> = (0..space.region_count()).collect();
    grouped_per_level_design("all regions per level", space, &[all], exposure_secs)
}

/// Each (region, level) alone: the baseline.
pub fn one_at_a_time_design(
    space: &UnknownSpace,
    exposure_secs: f64,
) -> Result<Design, DesignError> {
    let singles: Vec<Vec<usize>> = (0..space.region_count()).map(|l| vec![l]).collect();
    grouped_per_level_design("one at a time", space, &singles, exposure_secs)
}

/// Regions with exactly equal full scale, in order of first appearance: the groups for
/// which "all regions per level" can still make `H` when the `S_l` differ.
pub fn regions_grouped_by_full_scale(region_full_scale: &[f64]) -> Vec<Vec<usize>> {
    let mut groups: Vec<(f64, Vec<usize>)> = Vec::new();
    for (region, &scale) in region_full_scale.iter().enumerate() {
        match groups.iter_mut().find(|(s, _)| *s == scale) {
            Some((_, members)) => members.push(region),
            None => groups.push((scale, vec![region])),
        }
    }
    groups.into_iter().map(|(_, members)| members).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_design_is_block_s_matrix_per_level_rotation() {
        let space = UnknownSpace::new(7, 0, 2).unwrap();
        let design = seed_s_matrix_design(&space, 7, 1.0).unwrap();
        assert_eq!(design.frames.len(), 21);
        let w = design.matrix(&space).unwrap();
        // Square and every unknown lit (m+1)/2 = 4 times; each frame lights 4 regions.
        for u in 0..21 {
            assert_eq!(w.column(u).sum(), 4.0);
        }
        for row in w.row_iter() {
            assert_eq!(row.sum(), 4.0);
        }
        // Full rank: demultiplexable.
        assert_eq!(w.clone().svd(false, false).rank(1e-9), 21);
        // Frame (b=1, k): region l shows level (1 + l) mod 3.
        let frame = &design.frames[7];
        for (l, level) in frame.level_of_region.iter().enumerate() {
            if let Some(level) = level {
                assert_eq!(*level, ((1 + l) % 3) as i32);
            }
        }
    }

    #[test]
    fn regions_beyond_one_block_get_frames_of_their_own() {
        let space = UnknownSpace::new(10, 0, 1).unwrap();
        let design = seed_s_matrix_design(&space, 7, 1.0).unwrap();
        let w = design.matrix(&space).unwrap();
        assert_eq!(w.clone().svd(false, false).rank(1e-9), 20);
        for frame in &design.frames {
            let lit: Vec<usize> = (0..10)
                .filter(|&l| frame.level_of_region[l].is_some())
                .collect();
            assert!(lit.iter().all(|&l| l < 7) || lit.iter().all(|&l| l >= 7));
        }
    }

    #[test]
    fn groups_are_checked_and_scale_groups_found() {
        let space = UnknownSpace::new(3, 0, 0).unwrap();
        assert!(grouped_per_level_design("x", &space, &[vec![0, 1], vec![1]], 1.0).is_err());
        assert!(grouped_per_level_design("x", &space, &[vec![3]], 1.0).is_err());
        assert!(grouped_per_level_design("x", &space, &[vec![]], 1.0).is_err());
        assert_eq!(
            regions_grouped_by_full_scale(&[1.0, 2.0, 1.0, 3.0]),
            vec![vec![0, 2], vec![1], vec![3]]
        );
        assert_eq!(one_at_a_time_design(&space, 1.0).unwrap().frames.len(), 3);
    }
}
