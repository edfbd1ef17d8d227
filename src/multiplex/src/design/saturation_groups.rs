//! Groups of regions that can be lit together at the camera's longest exposure without
//! the saturation cut: a glossy highlight makes the all-regions frame of a level
//! expensive (every pixel gets the short exposure it forces), and lighting the
//! highlight's region apart keeps the others' frames long.

use crate::noise::{validate_samples, NoiseError, NoiseModel, PixelSample};
use crate::unknowns::UnknownSpace;

/// First-fit decreasing: regions in order of their brightest rate (over samples and
/// levels), each into the first group where, for every level and sample, the group's
/// light plus black and dark over `max_exposure_secs` stays within
/// `full_well_fill_fraction × full_well_e`; otherwise a new group. A region too bright
/// on its own gets a group of its own. Groups are returned sorted by their first region.
pub fn unsaturated_region_groups(
    space: &UnknownSpace,
    noise: &NoiseModel,
    samples: &[PixelSample],
) -> Result<Vec<Vec<usize>>, NoiseError> {
    noise.validate()?;
    validate_samples(samples, space.unknown_count())?;
    let limit_e_per_s = noise.full_well_fill_fraction * noise.full_well_e / noise.max_exposure_secs;
    let levels: Vec<i32> = space.levels().collect();
    let rate = |p: usize, region: usize, level: i32| {
        space
            .index(region, level)
            .map_or(0.0, |u| samples[p].component_rates_e_per_s[u])
    };
    let brightest = |region: usize| {
        (0..samples.len())
            .flat_map(|p| levels.iter().map(move |&level| (p, level)))
            .map(|(p, level)| rate(p, region, level))
            .fold(0.0, f64::max)
    };
    let fits = |group: &[usize], extra: usize| {
        (0..samples.len()).all(|p| {
            levels.iter().all(|&level| {
                let light: f64 = group
                    .iter()
                    .chain(std::iter::once(&extra))
                    .map(|&l| rate(p, l, level))
                    .sum();
                light + samples[p].black_rate_e_per_s + noise.dark_current_e_per_s <= limit_e_per_s
            })
        })
    };
    let mut order: Vec<usize> = (0..space.region_count()).collect();
    order.sort_by(|&a, &b| brightest(b).total_cmp(&brightest(a)).then(a.cmp(&b)));
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for region in order {
        match groups.iter_mut().find(|g| fits(g, region)) {
            Some(group) => group.push(region),
            None => groups.push(vec![region]),
        }
    }
    for group in &mut groups {
        group.sort_unstable();
    }
    groups.sort();
    Ok(groups)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_highlight_region_is_split_off_and_dim_regions_stay_together() {
        let space = UnknownSpace::new(4, 0, 0).unwrap();
        let noise = NoiseModel {
            dark_current_e_per_s: 0.0,
            read_noise_e: 1.0,
            electrons_per_count: 1.0,
            full_well_e: 1000.0,
            max_exposure_secs: 1.0,
            full_well_fill_fraction: 0.8,
        };
        let dim = PixelSample {
            component_rates_e_per_s: vec![100.0, 100.0, 100.0, 100.0],
            black_rate_e_per_s: 10.0,
        };
        assert_eq!(
            unsaturated_region_groups(&space, &noise, std::slice::from_ref(&dim)).unwrap(),
            vec![vec![0, 1, 2, 3]]
        );
        let mut glossy = dim.clone();
        glossy.component_rates_e_per_s[2] = 5000.0;
        assert_eq!(
            unsaturated_region_groups(&space, &noise, &[dim, glossy]).unwrap(),
            vec![vec![0, 1, 3], vec![2]]
        );
    }
}
