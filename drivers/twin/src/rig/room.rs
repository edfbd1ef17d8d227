//! The room around the rig as a diffuse enclosure (`LightPaths::room`): its walls,
//! floor and ceiling, of mean reflectance ρ and inner area A, are lit by the light the
//! screen sends into them, and light the object, the mirror sphere and the camera back.
//!
//! ```text
//! Φ_s    = π Σ_p L_s(p) A_p                 (the Lambertian screen's flux)
//! L_room = ρ Φ_s / (π A) · Σ_{k<n} ρ^k      (n = path_depth − 1 room reflections)
//! L_o(x) += L_room · R(x),  R(x) = ∫_{Ω_room(x)} f_r(x, ω, ωo) (n·ω)⁺ dω
//! ```
//!
//! the integrating-sphere model: after its first reflection the room's light is
//! uniform over its surface, and each further reflection keeps ρ of it. `Ω_room(x)` is
//! the hemisphere at `x` less the directions that reach the screen (whose light is the
//! screen's own, rendered by the transport) or that the object, the board, the sphere
//! or a body blocks (bodies are black). `R(x)` is frame-independent, made once per
//! pose: a stratified, cosine-weighted quadrature of `samples²` directions per shading
//! point over the directions that are neither blocked nor on the screen's unlit part,
//! less the lit screen's own share `∫_S f_r (n·ω)⁺ V dω`, which the transport gives
//! exactly (the shading point's light under a screen of unit radiance). The lit
//! screen's outline, where a quadrature is least accurate, then cancels; what is left
//! is the quadrature's error at the edges of what blocks the room (`vilcap bench
//! twin`'s `room_rel_error`). Per frame the room costs one sum over the projector's
//! pixels and one multiply-add per shading point.
//!
//! Not in the model: the room's light on the screen and back (the screen's own
//! reflection of `L_room`, a path of depth 3, below 1 % of the screen's radiance for
//! a lab's ρ), the projector's light that misses the screen, and shadows the rig casts
//! on the room's walls.

use super::radiance::ScreenRadiance;
use super::scene::{PoseScene, ShadePoint};
use super::screen::hit_screen;
use super::vecm::norm;
use crate::geometry::vec3::cross;
use super::world::{LightPaths, RoomBounce};

/// The room's radiance for a frame (camera RGB, relative units); zero without a room.
pub(crate) fn room_radiance(paths: &LightPaths, screen: &ScreenRadiance) -> [f64; 3] {
    let Some(RoomBounce { reflectance_rel: rho, area_m2 }) = paths.room else { return [0.0; 3] };
    let reflections = paths.path_depth.saturating_sub(1);
    if reflections == 0 {
        return [0.0; 3];
    }
    let mut sum = [0.0; 3];
    for (l, f) in screen.radiance_rel.iter().zip(&screen.footprints.pixels) {
        if let Some(f) = f {
            for c in 0..3 {
                sum[c] += l[c] * f.area_m2;
            }
        }
    }
    // Σ_{k<n} ρ^k
    let series: f64 = (0..reflections).map(|k| rho.powi(k as i32)).sum();
    sum.map(|s| rho * s / area_m2 * series)
}

/// R(x) of every shading point: `samples × samples` strata of the cosine-weighted
/// hemisphere, each stratum's centre traced (the estimator f_r · π per direction),
/// less `lit_screen[k]`, the point's light under a unit-radiance screen. `lit(panel,
/// point)`: is this screen point in a projector pixel's footprint?
pub(crate) fn room_kernels(
    scene: &PoseScene,
    points: &[ShadePoint],
    lit_screen: &[[f64; 3]],
    lit: &(dyn Fn(usize, [f64; 3]) -> bool + Sync),
    samples: u32,
    threads: usize,
) -> Vec<[f32; 3]> {
    const CHUNK: usize = 64;
    let chunks = points.len().div_ceil(CHUNK) as u32;
    super::render::par_rows(chunks, threads, |c| {
        let range = c as usize * CHUNK..((c as usize + 1) * CHUNK).min(points.len());
        points[range.clone()]
            .iter()
            .zip(&lit_screen[range])
            .map(|(sp, s)| {
                let open = open_hemisphere(scene, sp, lit, samples);
                // Never below zero: a quadrature a little short of the exact screen
                // share where the room is all but closed off.
                [0, 1, 2].map(|k| (open[k] - s[k]).max(0.0) as f32)
            })
            .collect::<Vec<_>>()
    })
    .into_iter()
    .flatten()
    .collect()
}

/// ∫ f_r (n·ω)⁺ over the directions that reach the room or the lit screen.
fn open_hemisphere(scene: &PoseScene, sp: &ShadePoint, lit: &(dyn Fn(usize, [f64; 3]) -> bool + Sync), samples: u32) -> [f64; 3] {
    let n = sp.normal;
    // An orthonormal frame about n.
    let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let t1 = {
        let t = cross(helper, n);
        let l = norm(t);
        t.map(|c| c / l)
    };
    let t2 = cross(n, t1);
    let mut sum = [0.0; 3];
    let weight = std::f64::consts::PI / f64::from(samples * samples);
    for j in 0..samples {
        for i in 0..samples {
            // Malley's method: a uniform point on the disc (concentric map of the
            // stratum's centre), lifted to the hemisphere, is cosine-distributed.
            let (u, v) = ((f64::from(i) + 0.5) / f64::from(samples), (f64::from(j) + 0.5) / f64::from(samples));
            let (dx, dy) = concentric_disc(u, v);
            let z = (1.0 - dx * dx - dy * dy).max(0.0).sqrt();
            let dir = [0, 1, 2].map(|k| dx * t1[k] + dy * t2[k] + z * n[k]);
            if !open_direction(scene, sp, dir, lit) {
                continue;
            }
            let f = sp.brdf.eval(n, dir, sp.wo);
            for c in 0..3 {
                sum[c] += f[c] * weight;
            }
        }
    }
    sum
}

/// Shirley and Chiu's concentric map of the unit square onto the unit disc (area
/// preserving, so strata stay equal in area).
fn concentric_disc(u: f64, v: f64) -> (f64, f64) {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    if a == 0.0 && b == 0.0 {
        return (0.0, 0.0);
    }
    let quarter = std::f64::consts::FRAC_PI_4;
    let (r, phi) = if a.abs() > b.abs() { (a, quarter * (b / a)) } else { (b, 2.0 * quarter - quarter * (a / b)) };
    (r * phi.cos(), r * phi.sin())
}

/// Does the ray from `sp` along `dir` reach the room or the lit screen's front: not
/// blocked by the object, the board, the sphere or a body, and not on the screen's back
/// or its unlit part?
fn open_direction(scene: &PoseScene, sp: &ShadePoint, dir: [f64; 3], lit: &(dyn Fn(usize, [f64; 3]) -> bool + Sync)) -> bool {
    let panels = &scene.world.screen.panels;
    match hit_screen(panels, sp.origin_m, dir) {
        Some((panel, t, _)) => {
            let front = super::vecm::dot(super::screen::panel_normal(&panels[panel]), dir) < 0.0;
            let at = super::vecm::add_scaled(sp.origin_m, dir, t);
            front && lit(panel, at) && !scene.blocked(sp.origin_m, dir, t)
        }
        None => !scene.blocked(sp.origin_m, dir, f64::INFINITY),
    }
}

/// Does a mirror sphere's reflected ray (from `origin` along `dir`) see the room?
pub(crate) fn reflection_sees_room(scene: &PoseScene, origin: [f64; 3], dir: [f64; 3]) -> bool {
    hit_screen(&scene.world.screen.panels, origin, dir).is_none() && !scene.blocked(origin, dir, f64::INFINITY)
}
