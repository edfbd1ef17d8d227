//! The chooser in three regimes, checked against simulation: it must pick the design
//! whose simulated `var(H)` is lowest.
//!
//! Seven regions (one S-matrix block, m = 7), levels 0 and 1, equal full scales, a
//! budget of 28 frames. Candidates: every budget split of the seed's S-matrix scheme,
//! all regions per level and one at a time, plus the c-optimal exchange started from
//! the best of them.

use vilcap_multiplex::{
    all_regions_per_level_design, c_optimal_from_best, choose, frame_budget_variants,
    grouped_per_level_design, one_at_a_time_design, predict, seed_s_matrix_design,
    unsaturated_region_groups, Design, ExchangeOptions, HdrTarget, NoiseModel, PixelSample,
    UnknownSpace,
};

use crate::simulator::simulate_pooled;

pub const REGIONS: usize = 7;
pub const FRAME_BUDGET: usize = 28;

pub struct Regime {
    pub name: &'static str,
    pub target: HdrTarget,
    pub noise: NoiseModel,
    pub samples: Vec<PixelSample>,
}

fn space() -> UnknownSpace {
    UnknownSpace::new(REGIONS, 0, 1).expect("valid space")
}

/// Smoothly varying rates: `base` at level 0, a third of it at the sparser top level.
fn samples(base_e_per_s: f64, black_e_per_s: f64, count: usize) -> Vec<PixelSample> {
    let space = space();
    (0..count)
        .map(|p| PixelSample {
            component_rates_e_per_s: (0..space.unknown_count())
                .map(|u| {
                    let unknown = space.unknown(u).expect("in range");
                    let level_factor = if unknown.level == 1 { 0.35 } else { 1.0 };
                    let wobble = 1.0
                        + 0.5
                            * ((p * 5 + unknown.region * 3) as f64 + 0.7 * unknown.level as f64)
                                .sin();
                    base_e_per_s * level_factor * wobble
                })
                .collect(),
            black_rate_e_per_s: black_e_per_s * (1.0 + 0.2 * (p as f64).cos()),
        })
        .collect()
}

pub fn read_limited() -> Regime {
    Regime {
        name: "read-limited",
        target: HdrTarget::new(space(), &[1.0; REGIONS]).expect("valid target"),
        noise: NoiseModel {
            dark_current_e_per_s: 1.0,
            read_noise_e: 20.0,
            electrons_per_count: 2.0,
            full_well_e: 20_000.0,
            max_exposure_secs: 1.0,
            full_well_fill_fraction: 0.8,
        },
        samples: samples(4.0, 0.5, 5),
    }
}

pub fn photon_limited() -> Regime {
    Regime {
        name: "photon-limited",
        target: HdrTarget::new(space(), &[1.0; REGIONS]).expect("valid target"),
        noise: NoiseModel {
            dark_current_e_per_s: 5.0,
            read_noise_e: 3.0,
            electrons_per_count: 1.0,
            full_well_e: 100_000.0,
            max_exposure_secs: 1.0,
            full_well_fill_fraction: 0.8,
        },
        samples: samples(2_000.0, 40.0, 5),
    }
}

/// A glossy highlight on a bright, photon-limited object: at one sample in a thousand,
/// region 2 at the top level is 10⁶ e/s, so every frame showing it is cut to 0.08 s —
/// the all-regions top-level frame included, for every pixel, where the other regions'
/// light then carries the shot noise of a short exposure. (The other samples are four
/// profiles, 250 pixels each: a highlight is a small part of an image.)
pub fn highlight() -> Regime {
    let mut others = samples(2_000.0, 40.0, 5);
    let mut highlight = others.remove(0);
    highlight.component_rates_e_per_s[space().index(2, 1).expect("in range")] = 1.0e6;
    let mut all = vec![highlight];
    for profile in &others {
        all.extend(std::iter::repeat_n(profile.clone(), 250));
    }
    Regime {
        name: "highlight",
        target: HdrTarget::new(space(), &[1.0; REGIONS]).expect("valid target"),
        noise: photon_limited().noise,
        samples: all,
    }
}

pub struct UnitResult {
    pub unit_name: String,
    pub design: Design,
    pub predicted: f64,
}

/// The best-predicted budget split of each unit design, and the c-optimal design.
pub fn best_of_each(regime: &Regime) -> Vec<UnitResult> {
    let space = *regime.target.space();
    let exposure = regime.noise.max_exposure_secs;
    let units = [
        seed_s_matrix_design(&space, 7, exposure).expect("m = 7 exists"),
        all_regions_per_level_design(&space, exposure).expect("valid"),
        one_at_a_time_design(&space, exposure).expect("valid"),
        grouped_per_level_design(
            "unsaturated groups per level",
            &space,
            &unsaturated_region_groups(&space, &regime.noise, &regime.samples).expect("valid"),
            exposure,
        )
        .expect("valid"),
    ];
    let mut results: Vec<UnitResult> = units
        .iter()
        .map(|unit| {
            let variants = frame_budget_variants(unit, FRAME_BUDGET, 1, exposure).expect("fits");
            let choice = choose(&variants, &regime.target, &regime.noise, &regime.samples)
                .expect("feasible");
            UnitResult {
                unit_name: unit.name.clone(),
                design: choice.design,
                predicted: choice.predicted_var_h_pooled,
            }
        })
        .collect();
    let starts: Vec<Design> = results.iter().map(|r| r.design.clone()).collect();
    let exchange = c_optimal_from_best(
        &starts,
        &regime.target,
        &regime.noise,
        &regime.samples,
        ExchangeOptions::default(),
    )
    .expect("feasible");
    results.push(UnitResult {
        unit_name: "c-optimal".into(),
        design: exchange.design,
        predicted: exchange.prediction.var_h_pooled,
    });
    results
}

struct Checked {
    /// The unit name of the chooser's pick over all candidates.
    chosen: String,
    /// Its pick among the structured designs alone (no c-optimal search).
    chosen_structured: String,
    /// (unit, predicted, measured) pooled var(H).
    table: Vec<(String, f64, f64)>,
}

fn check_regime(regime: &Regime, trials: usize) -> Checked {
    let results = best_of_each(regime);
    let structured: Vec<Design> = results
        .iter()
        .filter(|r| r.unit_name != "c-optimal")
        .map(|r| r.design.clone())
        .collect();
    let structured_choice =
        choose(&structured, &regime.target, &regime.noise, &regime.samples).expect("feasible");
    let chosen_structured = results
        .iter()
        .find(|r| r.design.name == structured_choice.design.name)
        .expect("a candidate")
        .unit_name
        .clone();
    let designs: Vec<Design> = results.iter().map(|r| r.design.clone()).collect();
    let choice =
        choose(&designs, &regime.target, &regime.noise, &regime.samples).expect("feasible");
    let chosen = results
        .iter()
        .find(|r| r.design.name == choice.design.name)
        .expect("chosen is a candidate");
    let mut table = Vec::new();
    let mut measured_chosen = (0.0, 0.0);
    for (i, r) in results.iter().enumerate() {
        let prediction =
            predict(&r.design, &regime.target, &regime.noise, &regime.samples).expect("feasible");
        let measured = simulate_pooled(
            &r.design,
            &prediction,
            &regime.target,
            &regime.noise,
            &regime.samples,
            trials,
            1000 + i as u64,
        );
        println!(
            "{:>15} {:<60} predicted {:>12.4e} measured {:>12.4e} ± {:.1e} ({:+.2}%)",
            regime.name,
            r.design.name,
            r.predicted,
            measured.0,
            measured.1,
            100.0 * (measured.0 / r.predicted - 1.0)
        );
        // The prediction holds for every candidate, not only the chosen one.
        assert!(
            (measured.0 / r.predicted - 1.0).abs() < 4.0 * measured.1 / r.predicted + 0.01,
            "{}",
            r.design.name
        );
        if r.design.name == chosen.design.name {
            measured_chosen = measured;
        }
        if r.unit_name == "c-optimal" {
            println!("{}", describe(&r.design, &prediction));
        }
        table.push((r.unit_name.clone(), r.predicted, measured.0));
    }
    // The truly best: no candidate's simulated variance is clearly below the chosen one's.
    for (name, _, measured) in &table {
        assert!(
            measured_chosen.0 <= measured * 1.0 + 4.0 * measured_chosen.1,
            "{}: chose {} (measured {:.4e}) but {name} measured {measured:.4e}",
            regime.name,
            chosen.unit_name,
            measured_chosen.0
        );
    }
    Checked {
        chosen: chosen.unit_name.clone(),
        chosen_structured,
        table,
    }
}

fn measured_of(table: &[(String, f64, f64)], unit_prefix: &str) -> f64 {
    table
        .iter()
        .find(|(n, _, _)| n.starts_with(unit_prefix))
        .expect("unit present")
        .2
}

#[test]
fn read_limited_all_regions_wins() {
    let checked = check_regime(&read_limited(), 3000);
    let table = &checked.table;
    assert_eq!(checked.chosen_structured, "all regions per level");
    let all = measured_of(table, "all regions");
    let seed = measured_of(table, "seed");
    let one = measured_of(table, "one at a time");
    assert!(
        all < seed && seed < one,
        "all {all:.3e}, seed {seed:.3e}, one {one:.3e}"
    );
    // The exchange starts from all regions and only moves frames between the levels
    // (the top level's c = 10 deserves more of them) and the black frames.
    assert_eq!(checked.chosen, "c-optimal");
    println!(
        "read-limited: c-optimal / all regions = {:.3}",
        measured_of(table, "c-optimal") / all
    );
}

#[test]
fn photon_limited_choice_is_the_measured_best() {
    let checked = check_regime(&photon_limited(), 3000);
    let table = &checked.table;
    println!(
        "photon-limited chose {} (structured: {})",
        checked.chosen, checked.chosen_structured
    );
    assert_eq!(checked.chosen_structured, "all regions per level");
    assert!(measured_of(table, "all regions") < measured_of(table, "seed"));
    assert!(
        measured_of(table, "seed") > measured_of(table, "one at a time"),
        "photon noise: multiplexing loses"
    );
}

#[test]
fn highlight_makes_all_regions_lose() {
    let checked = check_regime(&highlight(), 3000);
    let table = &checked.table;
    println!(
        "highlight chose {} (structured: {})",
        checked.chosen, checked.chosen_structured
    );
    assert_ne!(checked.chosen, "all regions per level");
    assert_eq!(checked.chosen_structured, "unsaturated groups per level");
    let all = measured_of(table, "all regions");
    let best = table.iter().map(|t| t.2).fold(f64::INFINITY, f64::min);
    println!("highlight: best / all regions = {:.3}", best / all);
    assert!(best < 0.5 * all, "best {best:.3e} vs all regions {all:.3e}");
}

/// Distinct frame contents with their counts, exposures and weights, for the report.
fn describe(design: &Design, prediction: &vilcap_multiplex::Prediction) -> String {
    let mut rows: Vec<(String, usize, f64, f64)> = Vec::new();
    for (j, frame) in design.frames.iter().enumerate() {
        let content: String = frame
            .level_of_region
            .iter()
            .map(|l| l.map_or('.', |l| char::from_digit(l as u32, 10).unwrap_or('?')))
            .collect();
        match rows.iter_mut().find(|r| r.0 == content) {
            Some(row) => row.1 += 1,
            None => rows.push((
                content,
                1,
                prediction.exposures_secs[j],
                prediction.weights[j],
            )),
        }
    }
    rows.iter()
        .map(|(c, n, t, w)| format!("  {c} ×{n} Δt {t:.3} s w {w:+.3}"))
        .collect::<Vec<_>>()
        .join("\n")
}
