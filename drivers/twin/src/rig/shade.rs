//! Near-field direct light at a surface point (path depth 1):
//!
//! ```text
//! L_o(x, ωo) = Σ_p f_r(x, ωp, ωo) L_s(p) (n·ωp)⁺ (n_s·(−ωp))⁺ A_p / r_p² · V(x, p)
//! ```
//!
//! Fast: the Barnes–Hut walk of emitters.rs (one shadow ray per accepted node).
//! Reference: every lit pixel, s² sub-samples over its clipped footprint (exact
//! areas), one shadow ray each.

use super::emitters::EmitterTree;
use super::radiance::ScreenRadiance;
use super::scene::{Brdf, PoseScene, ShadePoint};
use super::polygon::clip_to_rect;
use super::vecm::{add_scaled, dot, inv_point, norm, point, sub};

/// Adds one emitter; `known_visible` skips the shadow ray when the caller traced it.
fn add_emitter(scene: &PoseScene, sp: &ShadePoint, pos: [f64; 3], normal: [f64; 3], flux: [f64; 3], total: &mut [f64; 3], known_visible: Option<bool>) {
    let d = sub(pos, sp.position_m);
    let r2 = dot(d, d);
    if !(r2 > 0.0) {
        return;
    }
    let r = r2.sqrt();
    let wi = d.map(|c| c / r);
    let (cos_x, cos_s) = (dot(sp.normal, wi), -dot(normal, wi));
    if !(cos_x > 0.0 && cos_s > 0.0) {
        return;
    }
    let f = sp.brdf.eval(sp.normal, wi, sp.wo);
    if f.iter().all(|&v| v == 0.0) {
        return;
    }
    // The shadow ray leaves from the terminator-safe origin, aimed at the emitter.
    if !known_visible.unwrap_or_else(|| visible(scene, sp, pos)) {
        return;
    }
    let g = cos_x * cos_s / r2;
    for c in 0..3 {
        total[c] += f[c] * flux[c] * g;
    }
}

/// The opening angle for a node seen along `dir`: θ for smooth (diffuse) transport,
/// `lobe_fraction` · α inside a GGX lobe (where D is above 5 % of its peak), because
/// the specular lobe's curvature, not the geometry, limits the node size there
/// (the relative error of a node of angular radius ρ in the lobe is ~ (ρ/α)² / 16).
pub(crate) fn opening_limit(sp: &ShadePoint, dir: [f64; 3], theta: f64, lobe_fraction: f64) -> f64 {
    let Brdf::Material(m) = &sp.brdf else { return theta };
    let h = add_scaled(dir, sp.wo, 1.0);
    let hn = norm(h);
    if !(hn > 0.0) {
        return theta;
    }
    let c = dot(sp.normal, h) / hn;
    if !(c > 0.0) {
        return theta;
    }
    let a2 = m.alpha() * m.alpha();
    let t2 = (1.0 - c * c) / (c * c);
    let rel = 1.0 / (1.0 + t2 / a2).powi(2);
    if rel > 0.05 {
        theta.min(lobe_fraction * m.alpha())
    } else {
        theta
    }
}

/// Could an analytic occluder (box, sphere, board) cut the cone from `x` toward a node
/// (centroid `c`, radius `r`)? Bounding spheres, conservative.
pub(crate) fn cone_near_occluder(scene: &PoseScene, x: [f64; 3], c: [f64; 3], r: f64) -> bool {
    let d = sub(c, x);
    let dist = norm(d);
    let spread = (r / dist).min(1.0).asin();
    let near = |b: [f64; 3], rb: f64| {
        let v = sub(b, x);
        let l = norm(v);
        if l <= rb {
            return true;
        }
        if l - rb > dist {
            return false;
        }
        let ang = (dot(v, d) / (l * dist)).clamp(-1.0, 1.0).acos();
        ang < spread + (rb / l).min(1.0).asin()
    };
    scene.occluder_spheres.iter().any(|(b, rb)| near(*b, *rb))
}

#[cfg(test)]
pub(crate) static RAYS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
#[cfg(test)]
pub(crate) static NODES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn visible(scene: &PoseScene, sp: &ShadePoint, pos: [f64; 3]) -> bool {
    #[cfg(test)]
    RAYS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let od = sub(pos, sp.origin_m);
    let ol = norm(od);
    ol > 0.0 && !scene.blocked(sp.origin_m, od.map(|c| c / ol), ol)
}

/// Fast near-field sum with opening angle `theta_rad` (`lobe_fraction` · α in a lobe).
/// A node is opened when it is too large, when it straddles the horizon at more than
/// θ/2, when it is larger than θ/2 and its cone meets an analytic occluder's bounding
/// sphere, or when the visibility of its children's centroids disagrees (tested near
/// an occluder, or where the centroid is blocked), so shadow edges are resolved down
/// to the pixels.
pub(crate) fn shade_fast(scene: &PoseScene, tree: &EmitterTree, sp: &ShadePoint, theta_rad: f64, lobe_fraction: f64) -> [f64; 3] {
    let mut total = [0.0; 3];
    let mut stack = vec![tree.root()];
    while let Some((level, x, y)) = stack.pop() {
        let node = tree.node(level, x, y);
        if !(node.weight > 0.0) {
            continue;
        }
        #[cfg(test)]
        NODES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if level == 0 {
            add_emitter(scene, sp, node.centroid_m, node.normal, node.flux, &mut total, None);
            continue;
        }
        let d = sub(node.centroid_m, sp.position_m);
        let dist = norm(d);
        let h = dot(sp.normal, d);
        if h < -node.radius_m {
            continue; // wholly below the horizon
        }
        let limit = opening_limit(sp, d.map(|c| c / dist), theta_rad, lobe_fraction);
        let straddles = h < node.radius_m;
        if node.radius_m > limit * dist || (straddles && node.radius_m > 0.5 * limit * dist) {
            stack.extend(tree.children(level, x, y));
            continue;
        }
        // Near an occluder's silhouette the cut is refined to θ/2 before the
        // agreement test, so a shadow edge cannot pass between the children's centroids.
        let near = cone_near_occluder(scene, sp.position_m, node.centroid_m, node.radius_m);
        if near && node.radius_m > 0.5 * limit * dist {
            stack.extend(tree.children(level, x, y));
            continue;
        }
        let v = visible(scene, sp, node.centroid_m);
        if !v || near {
            let agree = tree.children(level, x, y).map(|(l, cx, cy)| tree.node(l, cx, cy)).filter(|k| k.weight > 0.0).all(|k| visible(scene, sp, k.centroid_m) == v);
            if !agree {
                stack.extend(tree.children(level, x, y));
                continue;
            }
        }
        if v {
            add_emitter(scene, sp, node.centroid_m, node.normal, node.flux, &mut total, Some(true));
        }
    }
    total
}

/// Brute-force near-field sum. Each lit pixel's footprint is clipped to its panel (the
/// exact emitting polygon), fanned into triangles, and each triangle split into
/// `sub` × `sub` congruent sub-triangles sampled at their centroids (each weighted by
/// its exact area): the area is exact and the sum converges as `sub` grows.
pub(crate) fn shade_reference(scene: &PoseScene, screen: &ScreenRadiance, sp: &ShadePoint, sub_samples: u32) -> [f64; 3] {
    let mut total = [0.0; 3];
    let s = sub_samples.max(1) as usize;
    let panels = &scene.world.screen.panels;
    for (l, f) in screen.radiance_rel.iter().zip(&screen.footprints.pixels) {
        let Some(f) = f else { continue };
        if l.iter().all(|&c| c == 0.0) {
            continue;
        }
        let panel = &panels[f.panel as usize];
        let quad: Vec<[f64; 2]> = f.corners_m.iter().map(|c| { let q = inv_point(&panel.world_from_panel, *c); [q[0], q[1]] }).collect();
        let poly = clip_to_rect(&quad, [-0.5 * panel.width_m, -0.5 * panel.height_m], [0.5 * panel.width_m, 0.5 * panel.height_m]);
        for k in 1..poly.len().saturating_sub(1) {
            let (a, b, c) = (poly[0], poly[k], poly[k + 1]);
            let area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs();
            let da = area / (s * s) as f64;
            let at = |i: usize, j: usize| [a[0] + (i as f64 * (b[0] - a[0]) + j as f64 * (c[0] - a[0])) / s as f64, a[1] + (i as f64 * (b[1] - a[1]) + j as f64 * (c[1] - a[1])) / s as f64];
            let mut emit = |p: [[f64; 2]; 3]| {
                let q = [(p[0][0] + p[1][0] + p[2][0]) / 3.0, (p[0][1] + p[1][1] + p[2][1]) / 3.0];
                let pos = point(&panel.world_from_panel, [q[0], q[1], 0.0]);
                add_emitter(scene, sp, pos, f.normal, l.map(|x| x * da), &mut total, None);
            };
            for i in 0..s {
                for j in 0..s - i {
                    emit([at(i, j), at(i + 1, j), at(i, j + 1)]);
                    if i + j + 2 <= s {
                        emit([at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
                    }
                }
            }
        }
    }
    total
}
