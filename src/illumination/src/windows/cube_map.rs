//! The rasterised direction map in the board frame: a cube map of `N × N` texels per
//! face, each texel with its exact solid angle, and sets of its texels.
//!
//! Face `2k + s` (k = 0, 1, 2 for x, y, z; s = 0 for +, 1 for −) holds the directions
//! whose largest component is along axis k with that sign. On it,
//! `d ∝ ±e_k + u e_{k+1} + v e_{k+2}` (indices mod 3) for `u, v ∈ [−1, 1]`; texel
//! `(i, j)` covers `u ∈ [−1 + 2i/N, −1 + 2(i+1)/N]`, `v` likewise with `j`, and its
//! index is `face·N² + j·N + i`. A texel on the face plane at distance 1 spanning
//! `[x0, x1] × [y0, y1]` subtends exactly
//!
//! ```text
//! Ω = F(x1, y1) − F(x0, y1) − F(x1, y0) + F(x0, y0),   F(x, y) = atan2(xy, √(x² + y² + 1))
//! ```
//!
//! A direction belongs to a set when the texel containing it does; membership is
//! decided at texel centres, so a region's rasterised solid angle is the sum of the
//! texels whose centres fall inside it.

use super::error::WindowsError;
use nalgebra::Vector3;

/// The largest `N` accepted (6 · 4096² texels is about 100 million).
pub const MAX_FACE_TEXELS: usize = 4096;

#[derive(Debug, Clone, PartialEq)]
pub struct CubeMap {
    face_texels: usize,
    directions: Vec<Vector3<f64>>,
    solid_angles_sr: Vec<f64>,
}

fn axis(k: usize) -> Vector3<f64> {
    let mut v = Vector3::zeros();
    v[k % 3] = 1.0;
    v
}

/// The unnormalised direction at face coordinates `(u, v)` of `face`.
fn face_point(face: usize, u: f64, v: f64) -> Vector3<f64> {
    let (k, sign) = (face / 2, if face.is_multiple_of(2) { 1.0 } else { -1.0 });
    axis(k) * sign + axis(k + 1) * u + axis(k + 2) * v
}

fn corner_integral(x: f64, y: f64) -> f64 {
    (x * y).atan2((x * x + y * y + 1.0).sqrt())
}

impl CubeMap {
    pub fn new(face_texels: usize) -> Result<CubeMap, WindowsError> {
        if face_texels == 0 || face_texels > MAX_FACE_TEXELS {
            return Err(WindowsError::invalid("face_texels", format!("{face_texels} is not in 1..={MAX_FACE_TEXELS}")));
        }
        let n = face_texels;
        let edge = |i: usize| -1.0 + 2.0 * i as f64 / n as f64;
        let centre = |i: usize| -1.0 + (2.0 * i as f64 + 1.0) / n as f64;
        let mut directions = Vec::with_capacity(6 * n * n);
        let mut solid_angles_sr = Vec::with_capacity(6 * n * n);
        for face in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    directions.push(face_point(face, centre(i), centre(j)).normalize());
                    let (x0, x1, y0, y1) = (edge(i), edge(i + 1), edge(j), edge(j + 1));
                    solid_angles_sr.push(
                        corner_integral(x1, y1) - corner_integral(x0, y1) - corner_integral(x1, y0) + corner_integral(x0, y0),
                    );
                }
            }
        }
        Ok(CubeMap { face_texels, directions, solid_angles_sr })
    }

    pub fn face_texels(&self) -> usize {
        self.face_texels
    }

    pub fn texel_count(&self) -> usize {
        self.directions.len()
    }

    /// Unit direction of texel `texel`'s centre (board frame).
    pub fn direction(&self, texel: usize) -> Vector3<f64> {
        self.directions[texel]
    }

    pub fn solid_angle_sr(&self, texel: usize) -> f64 {
        self.solid_angles_sr[texel]
    }

    /// The texel holding direction `d` (any length); `None` for a zero or non-finite one.
    pub fn texel_of(&self, d: &Vector3<f64>) -> Option<usize> {
        if !d.iter().all(|c| c.is_finite()) {
            return None;
        }
        let k = (0..3).max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs()))?;
        let major = d[k];
        if major == 0.0 {
            return None;
        }
        let face = 2 * k + usize::from(major < 0.0);
        let n = self.face_texels;
        let index = |c: f64| (((c / major.abs() + 1.0) * 0.5 * n as f64).floor() as isize).clamp(0, n as isize - 1) as usize;
        let (i, j) = (index(d[(k + 1) % 3]), index(d[(k + 2) % 3]));
        Some(face * n * n + j * n + i)
    }

    /// The four texels sharing an edge with `texel`, across cube edges too.
    pub fn neighbours(&self, texel: usize) -> [usize; 4] {
        let n = self.face_texels;
        let (face, j, i) = (texel / (n * n), (texel / n) % n, texel % n);
        let centre = |i: usize| -1.0 + (2.0 * i as f64 + 1.0) / n as f64;
        let step = 2.0 / n as f64;
        let (u, v) = (centre(i), centre(j));
        // A point one texel beyond the face's edge lies on the next face's edge texel.
        [(u - step, v), (u + step, v), (u, v - step), (u, v + step)]
            .map(|(u, v)| self.texel_of(&face_point(face, u, v)).unwrap_or(texel))
    }

    /// Evaluate `f` at every texel's centre direction.
    pub fn sample(&self, f: impl Fn(&Vector3<f64>) -> f64) -> Vec<f64> {
        self.directions.iter().map(f).collect()
    }

    /// Texels whose centre direction `d` has `predicate(d)`.
    pub fn set_where(&self, predicate: impl Fn(&Vector3<f64>) -> bool) -> DirectionSet {
        DirectionSet { lit: self.directions.iter().map(predicate).collect() }
    }
}

/// A set of board-frame directions: texels of one [`CubeMap`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DirectionSet {
    lit: Vec<bool>,
}

impl DirectionSet {
    pub fn empty(map: &CubeMap) -> DirectionSet {
        DirectionSet::empty_of(map.texel_count())
    }

    pub(crate) fn empty_of(texel_count: usize) -> DirectionSet {
        DirectionSet { lit: vec![false; texel_count] }
    }

    pub fn texel_count(&self) -> usize {
        self.lit.len()
    }

    pub fn contains_texel(&self, texel: usize) -> bool {
        self.lit.get(texel).copied().unwrap_or(false)
    }

    pub fn insert(&mut self, texel: usize) {
        if let Some(l) = self.lit.get_mut(texel) {
            *l = true;
        }
    }

    /// Does the set hold direction `d`? (Zero or non-finite: no.)
    pub fn contains(&self, map: &CubeMap, d: &Vector3<f64>) -> bool {
        map.texel_of(d).is_some_and(|t| self.contains_texel(t))
    }

    pub fn len(&self) -> usize {
        self.lit.iter().filter(|&&l| l).count()
    }

    pub fn is_empty(&self) -> bool {
        !self.lit.iter().any(|&l| l)
    }

    pub fn texels(&self) -> impl Iterator<Item = usize> + '_ {
        self.lit.iter().enumerate().filter(|(_, &l)| l).map(|(t, _)| t)
    }

    pub fn solid_angle_sr(&self, map: &CubeMap) -> f64 {
        self.texels().map(|t| map.solid_angle_sr(t)).sum()
    }

    pub fn as_slice(&self) -> &[bool] {
        &self.lit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texels_tile_the_sphere_exactly() {
        for n in [1, 3, 16] {
            let map = CubeMap::new(n).unwrap();
            let total: f64 = (0..map.texel_count()).map(|t| map.solid_angle_sr(t)).sum();
            assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-12, "N = {n}: {total}");
        }
        assert!(CubeMap::new(0).is_err());
    }

    #[test]
    fn each_centre_maps_back_to_its_texel_and_the_texel_solid_angle_matches_a_fine_sum() {
        let map = CubeMap::new(8).unwrap();
        for t in 0..map.texel_count() {
            assert_eq!(map.texel_of(&map.direction(t)), Some(t));
            assert_eq!(map.texel_of(&(map.direction(t) * 7.5)), Some(t));
        }
        // Independent: Σ cos/r² dA over a 200 × 200 subdivision of one texel's face patch.
        let n = 8.0;
        let (x0, y0, side) = (-1.0 + 2.0 * 3.0 / n, -1.0 + 2.0 * 5.0 / n, 2.0 / n);
        let m = 200;
        let h = side / m as f64;
        let mut sum = 0.0;
        for a in 0..m {
            for b in 0..m {
                let (x, y) = (x0 + (a as f64 + 0.5) * h, y0 + (b as f64 + 0.5) * h);
                sum += h * h / (1.0 + x * x + y * y).powf(1.5);
            }
        }
        let texel = map.texel_of(&face_point(4, x0 + side / 2.0, y0 + side / 2.0)).unwrap();
        assert!((map.solid_angle_sr(texel) - sum).abs() < 1e-7 * sum.max(1.0), "{} vs {sum}", map.solid_angle_sr(texel));
        assert_eq!(map.texel_of(&Vector3::zeros()), None);
        assert_eq!(map.texel_of(&Vector3::new(f64::NAN, 0.0, 1.0)), None);
    }

    #[test]
    fn neighbours_are_mutual_and_close_across_cube_edges() {
        let map = CubeMap::new(6).unwrap();
        let step = 2.0 * std::f64::consts::PI / 4.0 / 6.0;
        for t in 0..map.texel_count() {
            for nb in map.neighbours(t) {
                assert_ne!(nb, t);
                assert!(map.neighbours(nb).contains(&t), "{t} → {nb} not mutual");
                let angle = map.direction(t).angle(&map.direction(nb));
                assert!(angle < 1.5 * step, "{t} → {nb}: {angle} rad");
            }
        }
    }
}
