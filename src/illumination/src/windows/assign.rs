//! Which window lights each direction, so that windows never overlap.
//!
//! Rule: a direction that several windows contain goes to the window in which it has
//! the largest angular margin (window.rs), ties to the lower index. The margin is how
//! far the direction is from its window's edge, so this keeps every lit direction as
//! far as the windows allow from an edge: that is where parallax (each edge moving by
//! about ρ/D for a surface point at ρ from the reference point) first turns a
//! direction doubly lit or unlit.
//!
//! Bright sources override the rule. A bright source is a connected set of texels
//! (edge neighbours, across cube edges) whose radiance exceeds the threshold; each is
//! given whole to one window: the one containing the largest share of its power
//! (radiance × solid angle), ties to the larger smallest margin over the source. Its
//! texels outside that window stay dark rather than being lit by another window, and
//! the report says how much of its power was kept.

use super::cube_map::{CubeMap, DirectionSet};
use super::error::WindowsError;
use super::window::Window;
use nalgebra::Vector3;

/// Per-texel board-frame radiance and the threshold above which a texel is bright.
#[derive(Debug, Clone, PartialEq)]
pub struct BrightSources {
    radiance: Vec<f64>,
    threshold: f64,
}

impl BrightSources {
    /// `radiance` per texel of `map` (any unit; non-negative and finite).
    pub fn new(map: &CubeMap, radiance: Vec<f64>, threshold: f64) -> Result<BrightSources, WindowsError> {
        if radiance.len() != map.texel_count() {
            return Err(WindowsError::invalid("radiance", format!("{} values for {} texels", radiance.len(), map.texel_count())));
        }
        if let Some(t) = radiance.iter().position(|r| !(r.is_finite() && *r >= 0.0)) {
            return Err(WindowsError::invalid(format!("radiance[{t}]"), format!("{} is not a finite radiance ≥ 0", radiance[t])));
        }
        if !threshold.is_finite() {
            return Err(WindowsError::invalid("threshold", "must be finite"));
        }
        Ok(BrightSources { radiance, threshold })
    }

    /// Radiance from a callback on board-frame unit directions (texel centres).
    pub fn from_fn(map: &CubeMap, radiance: impl Fn(&Vector3<f64>) -> f64, threshold: f64) -> Result<BrightSources, WindowsError> {
        BrightSources::new(map, map.sample(radiance), threshold)
    }

    /// The bright sources: connected components of texels above the threshold.
    pub fn components(&self, map: &CubeMap) -> Vec<Vec<usize>> {
        let bright = |t: usize| self.radiance[t] > self.threshold;
        let mut seen = vec![false; map.texel_count()];
        let mut components = Vec::new();
        for start in 0..map.texel_count() {
            if seen[start] || !bright(start) {
                continue;
            }
            seen[start] = true;
            let (mut stack, mut component) = (vec![start], Vec::new());
            while let Some(t) = stack.pop() {
                component.push(t);
                for n in map.neighbours(t) {
                    if !seen[n] && bright(n) {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
            component.sort_unstable();
            components.push(component);
        }
        components
    }
}

/// What became of one bright source.
#[derive(Debug, Clone, PartialEq)]
pub struct BrightSourceReport {
    pub texels: Vec<usize>,
    pub solid_angle_sr: f64,
    /// Σ radiance × solid angle over the source.
    pub power: f64,
    /// The window it was given to; `None` when no window contains any of it.
    pub window: Option<usize>,
    /// Share of its power inside that window (1 when it fits whole).
    pub kept_power_fraction: f64,
}

const NONE: u16 = u16::MAX;

/// Each texel's window (or none).
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    owner: Vec<u16>,
    window_count: usize,
    pub bright_sources: Vec<BrightSourceReport>,
}

impl Assignment {
    pub fn owner(&self, texel: usize) -> Option<usize> {
        self.owner.get(texel).filter(|&&o| o != NONE).map(|&o| o as usize)
    }

    pub fn window_count(&self) -> usize {
        self.window_count
    }

    /// The directions window `window`'s projector mask lights: its own, and each
    /// texel no window owns that lies at the outline of owned ones, given to the window
    /// that owns most of its four neighbours (ties to the lower index). Texels are
    /// owned by their centres, so without this a pixel near a window's outline whose
    /// texel's centre misses the screen would be dark in every window; with it no
    /// direction is lit by two windows either. A bright source's texels stay as
    /// assigned (it is kept whole in one window).
    pub fn mask_directions_for(&self, map: &CubeMap, window: usize) -> DirectionSet {
        let mut set = self.directions_for(window);
        let bright: std::collections::HashSet<usize> = self.bright_sources.iter().flat_map(|b| b.texels.iter().copied()).collect();
        for (t, &o) in self.owner.iter().enumerate() {
            if o != NONE || bright.contains(&t) {
                continue;
            }
            let mut votes = vec![0u8; self.window_count];
            for n in map.neighbours(t) {
                if let Some(w) = self.owner(n) {
                    votes[w] += 1;
                }
            }
            // The first window with the most votes (max_by_key keeps the last).
            let best = votes.iter().enumerate().rev().max_by_key(|(_, v)| **v).filter(|(_, v)| **v > 0).map(|(w, _)| w);
            if best == Some(window) {
                set.insert(t);
            }
        }
        set
    }

    /// The directions window `window` must light.
    pub fn directions_for(&self, window: usize) -> DirectionSet {
        let mut set = DirectionSet::empty_of(self.owner.len());
        for (t, &o) in self.owner.iter().enumerate() {
            if o as usize == window && o != NONE {
                set.insert(t);
            }
        }
        set
    }

    /// Solid angle lit by some window.
    pub fn union_sr(&self, map: &CubeMap) -> f64 {
        (0..self.owner.len()).filter(|&t| self.owner[t] != NONE).map(|t| map.solid_angle_sr(t)).sum()
    }
}

/// Assign every direction to the best window (module doc). All windows must be on `map`.
pub fn assign_directions(map: &CubeMap, windows: &[Window], bright: Option<&BrightSources>) -> Result<Assignment, WindowsError> {
    if windows.len() >= NONE as usize {
        return Err(WindowsError::invalid("windows", format!("{} windows; at most {}", windows.len(), NONE - 1)));
    }
    if let Some(i) = windows.iter().position(|w| w.lit.texel_count() != map.texel_count()) {
        return Err(WindowsError::invalid(format!("windows[{i}]"), "rasterised on another cube map"));
    }
    let mut owner: Vec<u16> = (0..map.texel_count())
        .map(|t| {
            let mut best: Option<(usize, f64)> = None;
            for (i, w) in windows.iter().enumerate() {
                if w.lit.contains_texel(t) && best.is_none_or(|(_, m)| w.margin_rad(t) > m) {
                    best = Some((i, w.margin_rad(t)));
                }
            }
            best.map_or(NONE, |(i, _)| i as u16)
        })
        .collect();

    let mut bright_sources = Vec::new();
    if let Some(b) = bright {
        if b.radiance.len() != map.texel_count() {
            return Err(WindowsError::invalid("bright", "radiance for another cube map"));
        }
        for texels in b.components(map) {
            let power_of = |ts: &mut dyn Iterator<Item = usize>| ts.map(|t| b.radiance[t] * map.solid_angle_sr(t)).sum::<f64>();
            let power = power_of(&mut texels.iter().copied());
            let solid_angle_sr = texels.iter().map(|&t| map.solid_angle_sr(t)).sum();
            let mut best: Option<(usize, f64, f64)> = None;
            for (i, w) in windows.iter().enumerate() {
                let inside = power_of(&mut texels.iter().copied().filter(|&t| w.lit.contains_texel(t)));
                if inside <= 0.0 {
                    continue;
                }
                let margin = texels.iter().map(|&t| w.margin_rad(t)).fold(f64::INFINITY, f64::min);
                let better = match best {
                    None => true,
                    Some((_, p, m)) => inside > p * (1.0 + 1e-9) || (inside >= p * (1.0 - 1e-9) && margin > m),
                };
                if better {
                    best = Some((i, inside, margin));
                }
            }
            for &t in &texels {
                owner[t] = match best {
                    Some((i, _, _)) if windows[i].lit.contains_texel(t) => i as u16,
                    _ => NONE,
                };
            }
            let kept = best.map_or(0.0, |(_, p, _)| if power > 0.0 { p / power } else { 1.0 });
            bright_sources.push(BrightSourceReport { texels, solid_angle_sr, power, window: best.map(|b| b.0), kept_power_fraction: kept });
        }
    }
    Ok(Assignment { owner, window_count: windows.len(), bright_sources })
}
