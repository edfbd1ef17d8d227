//! The hierarchy over projector pixels that makes near-field shading fast: a quadtree
//! (a pyramid of 2 × 2 merges) whose nodes hold, over the lit pixels below them,
//!
//! ```text
//! Φ_rgb = Σ L_s(p) A_p                    (the node's "intensity" sum)
//! c     = Σ w_p s_p / Σ w_p,  w_p = Σ_rgb L_s(p) A_p    (flux-weighted centroid)
//! n     = normalise(Σ w_p n_p)             (mean emitter normal)
//! r     ≥ max |s_p − c|                    (bounding radius, from the children)
//! ```
//!
//! Shading (shade.rs) opens a node whose angular radius r/|c − x| exceeds θ or whose
//! bounding sphere straddles the shading point's horizon, and otherwise evaluates the
//! whole node as one emitter at c (Barnes–Hut). A node with no light is never entered,
//! so a frame with one lit pixel costs one root-to-leaf walk per shading point. Using
//! the flux-weighted centroid makes the node's first moment exact, so the error of an
//! accepted node is second order in θ.

use super::radiance::ScreenRadiance;
use super::vecm::{add_scaled, norm, normalized, sub, weight};

#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Node {
    pub flux: [f64; 3],
    pub weight: f64,
    pub centroid_m: [f64; 3],
    pub normal: [f64; 3],
    pub radius_m: f64,
}

/// Level 0 is the pixels; the last level is a single root.
pub struct EmitterTree {
    pub(crate) levels: Vec<(u32, u32, Vec<Node>)>,
}

impl EmitterTree {
    pub fn build(screen: &ScreenRadiance) -> EmitterTree {
        let (w, h) = (screen.width_px(), screen.height_px());
        let leaves: Vec<Node> = screen
            .radiance_rel
            .iter()
            .zip(&screen.footprints.pixels)
            .map(|(l, f)| match f {
                Some(f) if weight(*l) > 0.0 => {
                    let flux = l.map(|c| c * f.area_m2);
                    Node { flux, weight: weight(flux), centroid_m: f.centre_m, normal: f.normal, radius_m: 0.0 }
                }
                _ => Node::default(),
            })
            .collect();
        let mut levels = vec![(w, h, leaves)];
        while {
            let (lw, lh, _) = levels.last().expect("at least one level");
            *lw > 1 || *lh > 1
        } {
            let (lw, lh, below) = levels.last().expect("at least one level");
            let (nw, nh) = (lw.div_ceil(2), lh.div_ceil(2));
            let mut nodes = Vec::with_capacity((nw * nh) as usize);
            for y in 0..nh {
                for x in 0..nw {
                    let kids: Vec<&Node> = (0..4)
                        .filter_map(|k| {
                            let (cx, cy) = (2 * x + (k & 1), 2 * y + (k >> 1));
                            (cx < *lw && cy < *lh).then(|| &below[(cy * lw + cx) as usize])
                        })
                        .filter(|n| n.weight > 0.0)
                        .collect();
                    let mut n = Node::default();
                    for k in &kids {
                        n.weight += k.weight;
                        for c in 0..3 {
                            n.flux[c] += k.flux[c];
                        }
                        n.centroid_m = add_scaled(n.centroid_m, k.centroid_m, k.weight);
                        n.normal = add_scaled(n.normal, k.normal, k.weight);
                    }
                    if n.weight > 0.0 {
                        n.centroid_m = n.centroid_m.map(|c| c / n.weight);
                        n.normal = normalized(n.normal).unwrap_or(kids[0].normal);
                        n.radius_m = kids.iter().map(|k| norm(sub(k.centroid_m, n.centroid_m)) + k.radius_m).fold(0.0, f64::max);
                    }
                    nodes.push(n);
                }
            }
            levels.push((nw, nh, nodes));
        }
        EmitterTree { levels }
    }

    pub(crate) fn root(&self) -> (usize, u32, u32) {
        (self.levels.len() - 1, 0, 0)
    }

    pub(crate) fn node(&self, level: usize, x: u32, y: u32) -> &Node {
        let (w, _, nodes) = &self.levels[level];
        &nodes[(y * w + x) as usize]
    }

    /// Children of a node that exist (bounds) — empty ones are filtered by the caller.
    pub(crate) fn children(&self, level: usize, x: u32, y: u32) -> impl Iterator<Item = (usize, u32, u32)> + '_ {
        let (w, h, _) = &self.levels[level - 1];
        let (w, h) = (*w, *h);
        (0..4u32).filter_map(move |k| {
            let (cx, cy) = (2 * x + (k & 1), 2 * y + (k >> 1));
            (cx < w && cy < h).then_some((level - 1, cx, cy))
        })
    }
}
