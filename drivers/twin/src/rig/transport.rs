//! Precomputed light transport for the frames of one pose.
//!
//! Light is linear in L_s, and everything but L_s is fixed within a pose, so a pose
//! keeps, per shading point, a fixed cut of a frame-independent tree over the screen
//! (the *geometry tree*: one quadtree per panel over the projector pixels, each node
//! holding the area-weighted centroid `c`, area and bounding radius of the pixels of
//! that panel below it) with visibility already tested, and per accepted node the
//! transport kernel and its gradient along the panel's axes (t₁, t₂) at `c`:
//!
//! ```text
//! K_rgb(s) = f_r(x, ω(s), ωo) · (n·ω)⁺ (n_s·(−ω))⁺ / |s − x|²,   ω(s) = (s − x)/|s − x|
//! L_o ≈ Σ_nodes [ K(c) · Φ + ∂K/∂t₁ · M₁ + ∂K/∂t₂ · M₂ ]            (per channel)
//! Φ   = Σ_p L_s(p) A_p,     M_i = Σ_p L_s(p) A_p ((s_p − c)·t_i)       (node moments)
//! ```
//!
//! The moments are the only frame-dependent input: one pass up the tree per frame
//! (`NodeMoments::build`). The first-order term makes the error of a node second order
//! in its angular size for any light distribution inside it, as the flux-weighted
//! centroid does for the per-frame walk (emitters.rs), so the fixed cut needs no
//! frame-dependent refinement. Leaves (single pixels) are kept with K·A_p and read
//! straight from L_s. Everything per frame is f32, structure-of-arrays, one
//! multiply-add chain per entry.
//!
//! The cut follows shade.rs's rules (θ, θ_lobe = fraction · α inside a GGX lobe,
//! horizon, occluder cones, visibility agreement of the children's centroids, except
//! that a node straddling the horizon or near an occluder is held to
//! ½ min(limit, θ_edge), θ_edge = `cut_edge_opening_rad`, not to ½ θ), with
//! the geometric centroids in place of the flux-weighted ones. ∂K: the geometric
//! factor's gradient is analytic,
//!
//! ```text
//! g = cos_x cos_s / r²,   ∂g/∂t = g · [ (n·t)/(n·d) − 4 (d·t)/r² ]   (d = c − x, t ⊥ n_s)
//! ```
//!
//! and the BRDF's is a central difference (step r_node/2) inside the lobe (where D is
//! above `GRADIENT_LOBE_REL` of its peak), zero elsewhere (there f varies on the scale
//! of the whole hemisphere and its gradient's share of the correction is below 1e-2
//! of an already small term).

use super::prepared::PreparedRig;
use super::radiance::ScreenRadiance;
use super::scene::{Brdf, PoseScene, ShadePoint};
use super::screen::ScreenFootprints;
use super::vecm::{add_scaled, dot, norm, sub, vector};
use super::world::RigWorld;

/// Inside the lobe where D exceeds this share of its peak, ∂f is differenced.
const GRADIENT_LOBE_REL: f64 = 0.01;

#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct GeoNode {
    pub centroid_m: [f64; 3],
    pub area_m2: f64,
    pub radius_m: f64,
}

#[derive(Debug)]
pub(crate) struct GeoLevel {
    pub width: u32,
    pub height: u32,
    /// Index of this level's first node in the moments array (levels ≥ 1 only).
    pub base: u32,
    pub nodes: Vec<GeoNode>,
    /// Per node: (c_node − c_parent)·(t₁, t₂), for the moment pass.
    pub offset_in_parent_m: Vec<[f32; 2]>,
}

#[derive(Debug)]
pub(crate) struct PanelTree {
    pub normal: [f64; 3],
    pub axes: [[f64; 3]; 2],
    /// Level 0 is the pixels (nodes with area 0 are not on this panel).
    pub levels: Vec<GeoLevel>,
    /// Per pixel: its emitting area on this panel (0 off it), for the moment pass.
    pub leaf_area_m2: Vec<f64>,
}

/// The frame-independent screen tree (one quadtree per panel).
#[derive(Debug)]
pub struct GeometryTree {
    pub(crate) panels: Vec<PanelTree>,
    /// Nodes of levels ≥ 1 over all panels: the length of a frame's moments.
    pub(crate) inner_nodes: u32,
    /// Frames' moment buffers, reused (every node is overwritten per frame).
    pub(crate) scratch: super::render::Scratch<[f32; 9]>,
}

impl GeometryTree {
    pub(crate) fn build(world: &RigWorld, fp: &ScreenFootprints) -> GeometryTree {
        let (w, h) = (fp.width_px, fp.height_px);
        let mut base = 0u32;
        let panels = world
            .screen
            .panels
            .iter()
            .enumerate()
            .map(|(k, panel)| {
                let axes = [vector(&panel.world_from_panel, [1.0, 0.0, 0.0]), vector(&panel.world_from_panel, [0.0, 1.0, 0.0])];
                let normal = vector(&panel.world_from_panel, [0.0, 0.0, 1.0]);
                let leaves: Vec<GeoNode> = fp
                    .pixels
                    .iter()
                    .map(|f| match f {
                        Some(f) if f.panel as usize == k && f.area_m2 > 0.0 => GeoNode { centroid_m: f.centre_m, area_m2: f.area_m2, radius_m: 0.0 },
                        _ => GeoNode::default(),
                    })
                    .collect();
                let leaf_area_m2 = leaves.iter().map(|n| n.area_m2).collect();
                let mut levels = vec![GeoLevel { width: w, height: h, base: u32::MAX, nodes: leaves, offset_in_parent_m: Vec::new() }];
                while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
                    let below = levels.last_mut().expect("at least one level");
                    let (lw, lh) = (below.width, below.height);
                    let (nw, nh) = (lw.div_ceil(2), lh.div_ceil(2));
                    let mut nodes = vec![GeoNode::default(); (nw * nh) as usize];
                    for y in 0..nh {
                        for x in 0..nw {
                            let n = &mut nodes[(y * nw + x) as usize];
                            let kids = children_of(lw, lh, x, y);
                            for (cx, cy) in kids.clone() {
                                let kid = &below.nodes[(cy * lw + cx) as usize];
                                n.area_m2 += kid.area_m2;
                                n.centroid_m = add_scaled(n.centroid_m, kid.centroid_m, kid.area_m2);
                            }
                            if n.area_m2 > 0.0 {
                                n.centroid_m = n.centroid_m.map(|c| c / n.area_m2);
                                n.radius_m = kids
                                    .filter(|(cx, cy)| below.nodes[(cy * lw + cx) as usize].area_m2 > 0.0)
                                    .map(|(cx, cy)| {
                                        let kid = &below.nodes[(cy * lw + cx) as usize];
                                        norm(sub(kid.centroid_m, n.centroid_m)) + kid.radius_m
                                    })
                                    .fold(0.0, f64::max);
                            }
                        }
                    }
                    below.offset_in_parent_m = (0..lw * lh)
                        .map(|i| {
                            let kid = &below.nodes[i as usize];
                            if kid.area_m2 > 0.0 {
                                let p = &nodes[((i / lw / 2) * nw + (i % lw) / 2) as usize];
                                let d = sub(kid.centroid_m, p.centroid_m);
                                [dot(d, axes[0]) as f32, dot(d, axes[1]) as f32]
                            } else {
                                [0.0; 2]
                            }
                        })
                        .collect();
                    levels.push(GeoLevel { width: nw, height: nh, base, nodes, offset_in_parent_m: Vec::new() });
                    base += nw * nh;
                }
                PanelTree { normal, axes, levels, leaf_area_m2 }
            })
            .collect();
        GeometryTree { panels, inner_nodes: base, scratch: Default::default() }
    }

    /// Bytes held (for the memory report).
    pub fn memory_bytes(&self) -> usize {
        self.panels.iter().flat_map(|p| &p.levels).map(|l| l.nodes.len() * std::mem::size_of::<GeoNode>() + l.offset_in_parent_m.len() * 8).sum()
    }
}

fn children_of(lw: u32, lh: u32, x: u32, y: u32) -> impl Iterator<Item = (u32, u32)> + Clone {
    (0..4u32).filter_map(move |k| {
        let (cx, cy) = (2 * x + (k & 1), 2 * y + (k >> 1));
        (cx < lw && cy < lh).then_some((cx, cy))
    })
}

/// A frame's node moments (levels ≥ 1): [Φ_r, Φ_g, Φ_b, M₁_r, M₂_r, M₁_g, M₂_g, M₁_b, M₂_b].
pub(crate) struct NodeMoments {
    pub values: Vec<[f32; 9]>,
}

impl NodeMoments {
    /// One pass up each panel's tree; rows of a level are split over threads (each
    /// node is computed alone from its children, so the thread count changes nothing).
    /// A child that is not on the panel has zero area and zero moments, so it adds
    /// exact zeros and needs no test.
    pub(crate) fn build(tree: &GeometryTree, screen: &ScreenRadiance, threads: usize) -> NodeMoments {
        let mut values = tree.scratch.take(tree.inner_nodes as usize);
        for panel in &tree.panels {
            for l in 1..panel.levels.len() {
                let (below, this) = (&panel.levels[l - 1], &panel.levels[l]);
                let (lw, lh) = (below.width as usize, below.height as usize);
                let (start, len) = (this.base as usize, (this.width * this.height) as usize);
                let (done, rest) = values.split_at_mut(start);
                let out = &mut rest[..len];
                let prev: &[[f32; 9]] = if l >= 2 { &done[below.base as usize..below.base as usize + lw * lh] } else { &[] };
                let row = this.width as usize;
                let offsets = &below.offset_in_parent_m;
                super::render::par_chunks(out, row, threads, |y, out_row| {
                    let rows = [2 * y, 2 * y + 1];
                    for (x, m) in out_row.iter_mut().enumerate() {
                        let mut acc = [0f32; 9];
                        for cy in rows {
                            if cy >= lh {
                                continue;
                            }
                            for cx in [2 * x, 2 * x + 1] {
                                if cx >= lw {
                                    continue;
                                }
                                let i = cy * lw + cx;
                                let [o1, o2] = offsets[i];
                                if l == 1 {
                                    let a = panel.leaf_area_m2[i];
                                    let lr = screen.radiance_rel[i];
                                    let kid = [(lr[0] * a) as f32, (lr[1] * a) as f32, (lr[2] * a) as f32];
                                    for c in 0..3 {
                                        acc[c] += kid[c];
                                        acc[3 + 2 * c] += kid[c] * o1;
                                        acc[4 + 2 * c] += kid[c] * o2;
                                    }
                                } else {
                                    let kid = &prev[i];
                                    for c in 0..3 {
                                        acc[c] += kid[c];
                                        acc[3 + 2 * c] += kid[3 + 2 * c] + kid[c] * o1;
                                        acc[4 + 2 * c] += kid[4 + 2 * c] + kid[c] * o2;
                                    }
                                }
                            }
                        }
                        *m = acc;
                    }
                });
            }
        }
        NodeMoments { values }
    }
}

/// The cut parameters.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CutParams {
    pub theta_rad: f64,
    /// Near an analytic occluder or across the horizon the opening angle is at most
    /// this (then halved).
    pub edge_theta_rad: f64,
    pub lobe_fraction: f64,
    pub object_visibility_rad: f64,
}

/// Per shading point, the fixed cut: inner-node entries (moment index, K and ∂K) and
/// leaf entries (pixel index, K·A_p), flat over all points.
#[derive(Default)]
pub(crate) struct Transport {
    /// Per point: end of its inner entries and of its leaf entries (starts are the
    /// previous point's ends).
    pub ends: Vec<(u32, u32)>,
    pub node_index: Vec<u32>,
    /// [K_r, K_g, K_b, ∂₁K_r, ∂₂K_r, ∂₁K_g, ∂₂K_g, ∂₁K_b, ∂₂K_b]
    pub node_kernel: Vec<[f32; 9]>,
    pub leaf_index: Vec<u32>,
    pub leaf_kernel: Vec<[f32; 3]>,
    /// Object (BVH) shadow rays traced while building (diagnostics).
    pub rays: u64,
}

impl Transport {
    pub(crate) fn memory_bytes(&self) -> usize {
        self.ends.len() * 8 + self.node_index.len() * (4 + 36) + self.leaf_index.len() * (4 + 12)
    }

    pub(crate) fn entries(&self) -> usize {
        self.node_index.len() + self.leaf_index.len()
    }

    pub(crate) fn range(&self, k: usize) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let (n0, l0) = if k == 0 { (0, 0) } else { self.ends[k - 1] };
        let (n1, l1) = self.ends[k];
        (n0 as usize..n1 as usize, l0 as usize..l1 as usize)
    }

    /// L_o of shading point `k` for a frame.
    #[inline]
    pub(crate) fn shade(&self, k: usize, moments: &NodeMoments, screen: &ScreenRadiance) -> [f64; 3] {
        let (nodes, leaves) = self.range(k);
        let mut acc = [0f32; 3];
        for (i, kern) in self.node_index[nodes.clone()].iter().zip(&self.node_kernel[nodes]) {
            let m = &moments.values[*i as usize];
            for c in 0..3 {
                acc[c] += kern[c] * m[c] + kern[3 + 2 * c] * m[3 + 2 * c] + kern[4 + 2 * c] * m[4 + 2 * c];
            }
        }
        let mut total = acc.map(f64::from);
        for (i, kern) in self.leaf_index[leaves.clone()].iter().zip(&self.leaf_kernel[leaves]) {
            let l = screen.radiance_rel[*i as usize];
            for c in 0..3 {
                total[c] += f64::from(kern[c]) * l[c];
            }
        }
        total
    }

    fn append(&mut self, other: Transport) {
        let (bn, bl) = self.ends.last().copied().unwrap_or((0, 0));
        self.ends.extend(other.ends.iter().map(|(n, l)| (n + bn, l + bl)));
        self.node_index.extend(other.node_index);
        self.node_kernel.extend(other.node_kernel);
        self.leaf_index.extend(other.leaf_index);
        self.leaf_kernel.extend(other.leaf_kernel);
        self.rays += other.rays;
    }

    /// The cuts of `points`, split over threads in chunks (order kept).
    pub(crate) fn build(rig: &PreparedRig, scene: &PoseScene, points: &[ShadePoint], params: CutParams, threads: usize) -> Transport {
        const CHUNK: usize = 64;
        let tree = rig.geometry_tree();
        let chunks = points.len().div_ceil(CHUNK) as u32;
        let parts = super::render::par_rows(chunks, threads, |c| {
            let mut t = Transport::default();
            let mut stack = Vec::new();
            for sp in &points[c as usize * CHUNK..((c as usize + 1) * CHUNK).min(points.len())] {
                cut_for_point(scene, tree, sp, params, &mut t, &mut stack);
                t.ends.push((t.node_index.len() as u32, t.leaf_index.len() as u32));
            }
            t
        });
        let mut all = Transport::default();
        for p in parts {
            all.append(p);
        }
        all
    }
}

/// (K_rgb, ∂K/∂t₁, ∂K/∂t₂) of an emitter point; `None` when it sends nothing.
fn kernel(sp: &ShadePoint, s: [f64; 3], n_s: [f64; 3]) -> Option<([f64; 3], f64, [f64; 3])> {
    let d = sub(s, sp.position_m);
    let r2 = dot(d, d);
    if !(r2 > 0.0) {
        return None;
    }
    let r = r2.sqrt();
    let wi = d.map(|c| c / r);
    let (cos_x, cos_s) = (dot(sp.normal, wi), -dot(n_s, wi));
    if !(cos_x > 0.0 && cos_s > 0.0) {
        return None;
    }
    Some((sp.brdf.eval(sp.normal, wi, sp.wo), cos_x * cos_s / r2, wi))
}

/// D(h)/D(peak) for the GGX lobe toward `dir` (0 for a Lambertian surface).
fn lobe_rel(sp: &ShadePoint, dir: [f64; 3]) -> f64 {
    let Brdf::Material(m) = &sp.brdf else { return 0.0 };
    let h = add_scaled(dir, sp.wo, 1.0);
    let hn = norm(h);
    if !(hn > 0.0) {
        return 0.0;
    }
    let c = dot(sp.normal, h) / hn;
    if !(c > 0.0) {
        return 0.0;
    }
    let t2 = (1.0 - c * c) / (c * c);
    1.0 / (1.0 + t2 / (m.alpha() * m.alpha())).powi(2)
}

/// Object rays are the expensive part of the cut (a BVH walk each; the analytic
/// occluders are closed-form). A node whose angular radius is at least half
/// `object_visibility_rad`, wholly above the horizon, whose centroid and children's
/// centroids all reach the screen past the object, marks its subtree clear of the
/// object: its descendants test only the analytic occluders.
fn cut_for_point(scene: &PoseScene, tree: &GeometryTree, sp: &ShadePoint, p: CutParams, out: &mut Transport, stack: &mut Vec<(usize, usize, u32, u32, bool)>) {
    use super::shade::{cone_near_occluder, opening_limit};
    stack.clear();
    for (k, panel) in tree.panels.iter().enumerate() {
        stack.push((k, panel.levels.len() - 1, 0, 0, false));
    }
    let mut rays = 0u64;
    let mut object_clear = |pos: [f64; 3]| {
        rays += 1;
        let od = sub(pos, sp.origin_m);
        let ol = norm(od);
        ol > 0.0 && !scene.blocked_by_object(sp.origin_m, od.map(|c| c / ol), ol)
    };
    // Away from every analytic occluder's bounding sphere only the object can block.
    let analytic_clear = |pos: [f64; 3], near: bool| {
        let od = sub(pos, sp.origin_m);
        let ol = norm(od);
        ol > 0.0 && !(near && scene.blocked_analytic(sp.origin_m, od.map(|c| c / ol), ol))
    };
    while let Some((k, level, x, y, clear)) = stack.pop() {
        let panel = &tree.panels[k];
        let lv = &panel.levels[level];
        let node = lv.nodes[(y * lv.width + x) as usize];
        if !(node.area_m2 > 0.0) {
            continue;
        }
        if level == 0 {
            let near = cone_near_occluder(scene, sp.position_m, node.centroid_m, 0.0);
            if let Some((f, g, _)) = kernel(sp, node.centroid_m, panel.normal) {
                if analytic_clear(node.centroid_m, near) && (clear || object_clear(node.centroid_m)) {
                    out.leaf_index.push(y * lv.width + x);
                    out.leaf_kernel.push(f.map(|v| (v * g * node.area_m2) as f32));
                }
            }
            continue;
        }
        let below = &panel.levels[level - 1];
        let kids = || children_of(below.width, below.height, x, y).filter(|(cx, cy)| below.nodes[(cy * below.width + cx) as usize].area_m2 > 0.0);
        let kid_centroid = |(cx, cy): (u32, u32)| below.nodes[(cy * below.width + cx) as usize].centroid_m;
        let d = sub(node.centroid_m, sp.position_m);
        let dist = norm(d);
        let h = dot(sp.normal, d);
        if h < -node.radius_m {
            continue;
        }
        let mut clear = clear;
        if !clear && h >= node.radius_m && node.radius_m >= 0.5 * p.object_visibility_rad * dist {
            clear = object_clear(node.centroid_m) && kids().all(|c| object_clear(kid_centroid(c)));
        }
        let limit = opening_limit(sp, d.map(|c| c / dist), p.theta_rad, p.lobe_fraction);
        let straddles = h < node.radius_m;
        let open = |stack: &mut Vec<_>| stack.extend(kids().map(|(cx, cy)| (k, level - 1, cx, cy, clear)));
        if node.radius_m > limit * dist || (straddles && node.radius_m > 0.5 * limit.min(p.edge_theta_rad) * dist) {
            open(stack);
            continue;
        }
        let near = cone_near_occluder(scene, sp.position_m, node.centroid_m, node.radius_m);
        if near && node.radius_m > 0.5 * limit.min(p.edge_theta_rad) * dist {
            open(stack);
            continue;
        }
        let mut vis = |pos: [f64; 3]| analytic_clear(pos, near) && (clear || object_clear(pos));
        let v = vis(node.centroid_m);
        if !v || near || !clear {
            // Where the centroid is blocked, or an occluder is near, the children's
            // centroids must agree before the node is taken whole.
            if (!v || near) && !kids().all(|c| vis(kid_centroid(c)) == v) {
                open(stack);
                continue;
            }
        }
        if !v {
            continue;
        }
        let Some((f, g, wi)) = kernel(sp, node.centroid_m, panel.normal) else { continue };
        // ∂g/∂t for g = (n·d)(−n_s·d)/r⁴ with t ⊥ n_s, written without dividing by n·d
        // so it stays finite for a node at the horizon.
        let r2 = dist * dist;
        let cos_s_r = -dot(panel.normal, d);
        let dg = panel.axes.map(|t| dot(sp.normal, t) * cos_s_r / (r2 * r2) - 4.0 * g * dot(d, t) / r2);
        let mut df = [[0.0; 3]; 2];
        // A node of one pixel (radius 0) has no first moment to correct.
        if node.radius_m > 0.0 && lobe_rel(sp, wi) > GRADIENT_LOBE_REL {
            let step = 0.5 * node.radius_m;
            for (i, t) in panel.axes.iter().enumerate() {
                let at = |sign: f64| kernel(sp, add_scaled(node.centroid_m, *t, sign * step), panel.normal).map(|(f, _, _)| f);
                // A difference across the horizon would be the clamp's, not f's.
                if let (Some(fp), Some(fm)) = (at(1.0), at(-1.0)) {
                    df[i] = [0, 1, 2].map(|c| (fp[c] - fm[c]) / (2.0 * step));
                }
            }
        }
        // Across the horizon K has a kink ((n·ω)⁺): no first-order term there.
        let (dg, df) = if straddles { ([0.0; 2], [[0.0; 3]; 2]) } else { (dg, df) };
        let mut kern = [0f32; 9];
        for c in 0..3 {
            kern[c] = (f[c] * g) as f32;
            kern[3 + 2 * c] = (f[c] * dg[0] + g * df[0][c]) as f32;
            kern[4 + 2 * c] = (f[c] * dg[1] + g * df[1][c]) as f32;
        }
        out.node_index.push(lv.base + y * lv.width + x);
        out.node_kernel.push(kern);
    }
    out.rays += rays;
}
