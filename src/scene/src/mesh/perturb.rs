//! A copy of the object as a scan would give it: noisy along the normals, placed a
//! little off where the board says, and coarser. The twin renders the true mesh and
//! hands the capture this one, so the core is tested against the geometry error a
//! real rig has.
//!
//! Decimation is by half-edge collapse: a vertex merges into a neighbour that keeps
//! its position and UV, so every surviving vertex is an original one (noised, offset)
//! and its UV is its own. A collapse is taken only if it keeps the surface a manifold
//! (the link condition) and flips no triangle. UV-seam vertices are never collapsed,
//! so seams stay closed; a mesh dense in seams decimates less than asked.

use super::error::MeshError;
use super::geometry::{cross, dot, norm, normalized, sub, Mesh};
use super::rng::SplitMix64;
use super::validate::{repair, validate, MeshRequirements};
use std::collections::HashSet;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerturbSpec {
    /// Each position moves along its normal by a uniform amount in ±`noise_m` (uniform,
    /// not Gaussian, so the error is bounded by it).
    pub noise_m: f64,
    pub seed: u64,
    /// Rigid translation in the board frame, as a mis-registered scan.
    pub offset_m: [f64; 3],
    /// Triangles to keep, as a fraction of the input's, in (0, 1]; 1 keeps all.
    pub decimate_to_fraction: f64,
}

/// The perturbed copy. Refuses a spec out of range and a mesh `validate` refuses
/// (non-manifold edges allowed: noise and offset need no topology; decimation then
/// works around them).
pub fn perturb(mesh: &Mesh, spec: &PerturbSpec) -> Result<Mesh, MeshError> {
    if !(spec.noise_m.is_finite() && spec.noise_m >= 0.0) {
        return Err(MeshError::InvalidSpec { field: "noise_m", reason: format!("{} is not ≥ 0", spec.noise_m) });
    }
    if !spec.offset_m.iter().all(|c| c.is_finite()) {
        return Err(MeshError::InvalidSpec { field: "offset_m", reason: format!("{:?} is not finite", spec.offset_m) });
    }
    let f = spec.decimate_to_fraction;
    if !(f > 0.0 && f <= 1.0) {
        return Err(MeshError::InvalidSpec { field: "decimate_to_fraction", reason: format!("{f} is not in (0, 1]") });
    }
    validate(mesh, &MeshRequirements { needs_uvs: false, allow_non_manifold: true })?;

    let class = mesh.position_classes();
    let normals = mesh.vertex_normals_area_weighted();
    // One draw per position class, in class order, so seam copies move together.
    let mut rng = SplitMix64::new(spec.seed);
    let mut amount = vec![0.0; class.len()];
    for i in 0..class.len() {
        amount[i] =
            if class[i] as usize == i { spec.noise_m * rng.symmetric_unit() } else { amount[class[i] as usize] };
    }
    let mut out = mesh.clone();
    for (i, p) in out.positions_m.iter_mut().enumerate() {
        let n = normals[i];
        for k in 0..3 {
            p[k] += n[k] * amount[i] + spec.offset_m[k];
        }
    }
    if f < 1.0 {
        let target = ((mesh.triangles.len() as f64) * f).ceil() as usize;
        out.triangles = Collapser::new(&out, &class).run(target);
        out = repair(out).0; // drop the collapsed vertices
    }
    if out.normals.is_some() {
        out.normals = Some(out.vertex_normals_area_weighted());
    }
    Ok(out)
}

/// Half-edge collapse state: triangles with liveness and, per vertex, its live triangles.
struct Collapser<'a> {
    pos: &'a [[f64; 3]],
    class: &'a [u32],
    movable: Vec<bool>,
    tris: Vec<[u32; 3]>,
    alive: Vec<bool>,
    live: usize,
    faces_of: Vec<Vec<usize>>,
}

impl<'a> Collapser<'a> {
    fn new(mesh: &'a Mesh, class: &'a [u32]) -> Self {
        let n = mesh.positions_m.len();
        let mut members = vec![0u32; n];
        class.iter().for_each(|&c| members[c as usize] += 1);
        let mut faces_of = vec![Vec::new(); n];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            tri.iter().for_each(|&v| faces_of[v as usize].push(t));
        }
        Collapser {
            pos: &mesh.positions_m,
            class,
            // Only a vertex alone at its position: a seam copy would need its twin moved too.
            movable: (0..n).map(|i| members[class[i] as usize] == 1).collect(),
            tris: mesh.triangles.clone(),
            alive: vec![true; mesh.triangles.len()],
            live: mesh.triangles.len(),
            faces_of,
        }
    }

    /// Collapse shortest edges first, in passes; within a pass a vertex next to a
    /// collapse is left for the next, which spreads the decimation over the surface.
    fn run(mut self, target: usize) -> Vec<[u32; 3]> {
        while self.live > target {
            let mut edges: Vec<(f64, u32, u32)> = Vec::new();
            for (t, tri) in self.tris.iter().enumerate() {
                if !self.alive[t] {
                    continue;
                }
                for k in 0..3 {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    if a < b && self.movable[a as usize] && self.movable[b as usize] {
                        edges.push((norm(sub(self.pos[a as usize], self.pos[b as usize])), a, b));
                    }
                }
            }
            edges.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
            let mut touched: HashSet<u32> = HashSet::new();
            let before = self.live;
            for (_, a, b) in edges {
                if self.live <= target {
                    break;
                }
                if touched.contains(&a) || touched.contains(&b) {
                    continue;
                }
                if self.try_collapse(b, a) || self.try_collapse(a, b) {
                    touched.extend(self.neighbours(a).into_iter().chain(self.neighbours(b)));
                    touched.extend([a, b]);
                }
            }
            if self.live == before {
                break; // nothing more can go without breaking the surface
            }
        }
        self.tris.iter().zip(&self.alive).filter(|(_, &a)| a).map(|(t, _)| *t).collect()
    }

    /// Position classes adjacent to vertex `v` (excluding its own).
    fn neighbours(&self, v: u32) -> HashSet<u32> {
        let own = self.class[v as usize];
        self.faces_of[v as usize]
            .iter()
            .flat_map(|&t| self.tris[t])
            .map(|w| self.class[w as usize])
            .filter(|&c| c != own)
            .collect()
    }

    /// Merge `gone` into `kept` if that leaves a manifold without flipped triangles.
    fn try_collapse(&mut self, gone: u32, kept: u32) -> bool {
        let (g, k) = (gone as usize, kept as usize);
        let shared: Vec<usize> = self.faces_of[g].iter().copied().filter(|&t| self.tris[t].contains(&kept)).collect();
        if shared.len() != 2 {
            return false; // not an edge any more, or a boundary / non-manifold one
        }
        // Link condition: the two ends share exactly the two opposite vertices.
        let opposite: HashSet<u32> = shared
            .iter()
            .flat_map(|&t| self.tris[t])
            .filter(|&w| w != gone && w != kept)
            .map(|w| self.class[w as usize])
            .collect();
        let common: HashSet<u32> = self.neighbours(gone).intersection(&self.neighbours(kept)).copied().collect();
        if opposite.len() != 2 || common != opposite {
            return false;
        }
        // No triangle around `gone` may flip or collapse when its corner moves to `kept`.
        let moved = self.pos[k];
        for &t in &self.faces_of[g] {
            if shared.contains(&t) {
                continue;
            }
            let c = self.tris[t].map(|w| self.pos[w as usize]);
            let c2 = self.tris[t].map(|w| if w == gone { moved } else { self.pos[w as usize] });
            let before = cross(sub(c[1], c[0]), sub(c[2], c[0]));
            let after = cross(sub(c2[1], c2[0]), sub(c2[2], c2[0]));
            match (normalized(before), normalized(after)) {
                (Some(n0), Some(n1)) if dot(n0, n1) > 0.5 && norm(after) > 1e-6 * norm(before) => {}
                _ => return false,
            }
        }
        for &t in &shared {
            self.alive[t] = false;
            self.live -= 1;
            for w in self.tris[t] {
                self.faces_of[w as usize].retain(|&x| x != t);
            }
        }
        let moving = std::mem::take(&mut self.faces_of[g]);
        for t in moving {
            for w in self.tris[t].iter_mut() {
                if *w == gone {
                    *w = kept;
                }
            }
            self.faces_of[k].push(t);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin;

    fn spec(noise_m: f64, offset_m: [f64; 3], fraction: f64) -> PerturbSpec {
        PerturbSpec { noise_m, seed: 42, offset_m, decimate_to_fraction: fraction }
    }

    /// Largest distance from a vertex of `p` to the nearest vertex of `m`.
    fn max_nearest_vertex_distance_m(p: &Mesh, m: &Mesh) -> f64 {
        p.positions_m
            .iter()
            .map(|&q| m.positions_m.iter().map(|&v| norm(sub(q, v))).fold(f64::MAX, f64::min))
            .fold(0.0, f64::max)
    }

    #[test]
    fn noise_only_is_bounded_deterministic_and_seed_dependent() {
        let m = builtin::uv_sphere(0.05, 32, 16);
        let s = spec(0.001, [0.0; 3], 1.0);
        let p = perturb(&m, &s).unwrap();
        assert_eq!(p.triangles, m.triangles);
        assert!(p.is_closed_manifold(), "seam copies moved together");
        let moved: Vec<f64> = p.positions_m.iter().zip(&m.positions_m).map(|(a, b)| norm(sub(*a, *b))).collect();
        let max = moved.iter().cloned().fold(0.0, f64::max);
        assert!(max <= 0.001 + 1e-15 && max > 0.0005, "{max}");
        assert_eq!(perturb(&m, &s).unwrap(), p);
        assert_ne!(perturb(&m, &PerturbSpec { seed: 43, ..s }).unwrap(), p);
    }

    #[test]
    fn decimated_copy_is_manifold_near_the_fraction_and_within_noise_plus_offset() {
        let m = builtin::default_object();
        let offset_m = [0.002, -0.001, 0.0005];
        let s = spec(0.0005, offset_m, 0.3);
        let p = perturb(&m, &s).unwrap();
        assert!(p.is_closed_manifold(), "decimation broke the surface");
        assert!(p.signed_volume_m3() > 0.0);
        let want = 0.3 * m.triangles.len() as f64;
        let got = p.triangles.len() as f64;
        assert!(got <= want + 2.0 && got > 0.8 * want, "{got} triangles for a target of {want}");
        let bound = 0.0005 + norm(offset_m);
        let d = max_nearest_vertex_distance_m(&p, &m);
        assert!(d <= bound + 1e-12, "{d} > {bound}");
        let uvs = p.uvs.as_ref().unwrap();
        assert_eq!(uvs.len(), p.positions_m.len());
        assert_eq!(p.normals.as_ref().unwrap().len(), p.positions_m.len());
        assert!(validate(&p, &MeshRequirements { needs_uvs: true, allow_non_manifold: false }).unwrap().is_clean());
    }

    #[test]
    fn surviving_vertices_keep_their_uvs() {
        let m = builtin::uv_sphere(0.05, 32, 16);
        let p = perturb(&m, &spec(0.0, [0.0; 3], 0.5)).unwrap();
        assert!(p.triangles.len() < m.triangles.len());
        // Without noise or offset every survivor is an original vertex, uv and all.
        for (q, uv) in p.positions_m.iter().zip(p.uvs.as_ref().unwrap()) {
            let i = m.positions_m.iter().position(|v| v == q).expect("a survivor is an original vertex");
            let same_uv = m.positions_m.iter().zip(m.uvs.as_ref().unwrap()).any(|(v, u)| v == q && u == uv);
            assert!(same_uv, "vertex {i} lost its uv");
        }
    }

    #[test]
    fn a_bad_spec_is_refused_by_field() {
        let m = builtin::uv_sphere(0.05, 8, 4);
        let e = perturb(&m, &spec(-1.0, [0.0; 3], 1.0)).unwrap_err();
        assert!(matches!(e, MeshError::InvalidSpec { field: "noise_m", .. }), "{e}");
        let e = perturb(&m, &spec(0.0, [0.0; 3], 0.0)).unwrap_err();
        assert!(matches!(e, MeshError::InvalidSpec { field: "decimate_to_fraction", .. }), "{e}");
        let e = perturb(&m, &spec(0.0, [f64::NAN, 0.0, 0.0], 1.0)).unwrap_err();
        assert!(matches!(e, MeshError::InvalidSpec { field: "offset_m", .. }), "{e}");
    }
}
