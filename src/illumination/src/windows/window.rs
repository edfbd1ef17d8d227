//! One window: the board directions in which the object's reference point sees lit
//! screen at one pose, rasterised on the cube map, with each direction's angular margin.
//!
//! Per texel with centre direction `ω_B`: the ray from `o_t = R_t o_B + c_t` along
//! `R_t ω_B` must meet the lit screen (front side) at `s`, with no occluder in between,
//! and (when the projector's centre is known) no occluder between the projector and
//! `s`. The set is taken at texel centres.
//!
//! The margin of a direction in its window is its angular distance to the nearest edge
//! of the window: the lit outline's edges (great-circle arcs between the outline's
//! vertices seen from `o_t`, exact) and, for each occluder nearer than the screen's
//! farthest vertex, the angular disc that bounds it (its bounding sphere seen from
//! `o_t`: a conservative edge, never farther than the box's true silhouette). Shadows
//! cast on the screen from the projector's side thin the window but are not edges of
//! the margin. Assignment (assign.rs) compares margins between windows.

use super::cube_map::{CubeMap, DirectionSet};
use super::lit_screen::LitScreen;
use super::occluders::{OrientedBox, Occluders};
use nalgebra::{Isometry3, Point3, Vector3};

/// What every window of a rig shares: the lit screen and occluders (both in `W`, the
/// board's occluders in `B`), and the object's reference point `o_B`.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowScene {
    pub screen: LitScreen,
    pub occluders: Occluders,
    pub reference_point_board_m: Point3<f64>,
}

/// The screen point lit toward `origin` along unit `direction_world`, if any: the first
/// screen hit with nothing in `boxes` before it or between it and the projector.
pub(crate) fn lit_point_along(
    screen: &LitScreen,
    boxes: &[OrientedBox],
    origin: &Point3<f64>,
    direction_world: &Vector3<f64>,
) -> Option<Point3<f64>> {
    let hit = screen.hit(origin, direction_world)?;
    if boxes.iter().any(|b| b.blocks_segment(origin, &hit.point_m)) || !screen.reaches(&hit.point_m, boxes) {
        return None;
    }
    Some(hit.point_m)
}

#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    pub lit: DirectionSet,
    margins_rad: Vec<f32>,
}

impl Window {
    /// The angular margin of `texel` (0 outside the window).
    pub fn margin_rad(&self, texel: usize) -> f64 {
        self.margins_rad.get(texel).copied().unwrap_or(0.0) as f64
    }

    pub fn solid_angle_sr(&self, map: &CubeMap) -> f64 {
        self.lit.solid_angle_sr(map)
    }
}

/// An arc of the window's edge, as unit directions in `B`, and its plane's unit normal.
struct Arc {
    a: Vector3<f64>,
    b: Vector3<f64>,
    normal: Vector3<f64>,
}

impl Arc {
    fn distance_rad(&self, d: &Vector3<f64>) -> f64 {
        let along = d - self.normal * self.normal.dot(d);
        let within = self.a.cross(&along).dot(&self.normal) >= 0.0 && along.cross(&self.b).dot(&self.normal) >= 0.0;
        if within {
            self.normal.dot(d).abs().min(1.0).asin()
        } else {
            d.angle(&self.a).min(d.angle(&self.b))
        }
    }
}

/// An occluder's bounding disc seen from `o_t`, in `B`.
struct Disc {
    centre: Vector3<f64>,
    radius_rad: f64,
}

/// Rasterise the window of the pose `world_from_board` (module doc).
pub fn rasterise_window(map: &CubeMap, scene: &WindowScene, world_from_board: &Isometry3<f64>) -> Window {
    let o_t = world_from_board * scene.reference_point_board_m;
    let boxes = scene.occluders.in_rig_frame(world_from_board);
    let board_from_world = world_from_board.rotation.inverse();
    let in_board = |p: &Point3<f64>| (board_from_world * (p - o_t)).normalize();
    let arcs: Vec<Arc> = scene
        .screen
        .boundary_edges()
        .iter()
        .filter_map(|(a, b)| {
            let (a, b) = (in_board(a), in_board(b));
            a.cross(&b).try_normalize(1e-15).map(|normal| Arc { a, b, normal })
        })
        .collect();
    let farthest_m = scene.screen.polygons().iter().flat_map(|p| p.vertices_m().iter()).map(|v| (v - o_t).norm()).fold(0.0, f64::max);
    let discs: Vec<Disc> = boxes
        .iter()
        .map(|b| b.bounding_sphere())
        .filter(|(c, r)| (c - o_t).norm() - r < farthest_m)
        .map(|(c, r)| {
            let distance = (c - o_t).norm();
            let radius_rad = if distance > r { (r / distance).asin() } else { std::f64::consts::PI };
            Disc { centre: in_board(&c), radius_rad }
        })
        .collect();

    let mut lit = DirectionSet::empty(map);
    let mut margins_rad = vec![0.0f32; map.texel_count()];
    for (texel, margin) in margins_rad.iter_mut().enumerate() {
        let d = map.direction(texel);
        if lit_point_along(&scene.screen, &boxes, &o_t, &(world_from_board.rotation * d)).is_none() {
            continue;
        }
        lit.insert(texel);
        let to_outline = arcs.iter().map(|a| a.distance_rad(&d)).fold(f64::INFINITY, f64::min);
        let to_occluders = discs.iter().map(|c| (d.angle(&c.centre) - c.radius_rad).max(0.0)).fold(f64::INFINITY, f64::min);
        *margin = to_outline.min(to_occluders) as f32;
    }
    Window { lit, margins_rad }
}

#[cfg(test)]
mod tests {
    use super::super::solid_angle::polygon_solid_angle_sr;
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use vilcap_scene::world::ScreenPlane;

    pub(crate) fn screen_at(distance_m: f64) -> LitScreen {
        let plane = ScreenPlane {
            centre_m: [0.0, distance_m, 0.0],
            x_axis: [1.0, 0.0, 0.0],
            y_axis: [0.0, 0.0, 1.0],
            normal: [0.0, -1.0, 0.0],
            width_m: 1.22,
            height_m: 0.91,
        };
        LitScreen::from_planes(&[plane]).unwrap()
    }

    fn generic_pose() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(0.05, -0.1, 0.2),
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8)), 0.7),
        )
    }

    #[test]
    fn an_off_centre_window_has_the_exact_polygon_solid_angle() {
        let map = CubeMap::new(128).unwrap();
        let scene = WindowScene { screen: screen_at(0.8), occluders: Occluders::default(), reference_point_board_m: Point3::new(0.02, 0.01, -0.03) };
        let pose = generic_pose();
        let window = rasterise_window(&map, &scene, &pose);
        let o_t = pose * scene.reference_point_board_m;
        let exact = polygon_solid_angle_sr(&o_t, scene.screen.polygons()[0].vertices_m());
        let got = window.solid_angle_sr(&map);
        assert!(((got - exact) / exact).abs() < 0.005, "{got} vs {exact}");
    }

    #[test]
    fn a_plate_in_front_of_the_screen_removes_its_own_solid_angle() {
        let map = CubeMap::new(128).unwrap();
        let plate = OrientedBox::axis_aligned([-0.1, 0.5, -0.05], [0.15, 0.501, 0.1]);
        let clear = WindowScene { screen: screen_at(1.0), occluders: Occluders::default(), reference_point_board_m: Point3::origin() };
        let blocked = WindowScene { occluders: Occluders { rig: vec![plate], board: vec![] }, ..clear.clone() };
        let pose = Isometry3::identity();
        let lost = rasterise_window(&map, &clear, &pose).solid_angle_sr(&map) - rasterise_window(&map, &blocked, &pose).solid_angle_sr(&map);
        let face = [[-0.1, 0.5, -0.05], [0.15, 0.5, -0.05], [0.15, 0.5, 0.1], [-0.1, 0.5, 0.1]].map(Point3::from);
        let exact = polygon_solid_angle_sr(&Point3::origin(), &face);
        assert!(((lost - exact) / exact).abs() < 0.05, "{lost} vs {exact}");
    }

    #[test]
    fn margins_are_the_angle_to_the_nearest_edge() {
        let map = CubeMap::new(64).unwrap();
        let scene = WindowScene { screen: screen_at(1.0), occluders: Occluders::default(), reference_point_board_m: Point3::origin() };
        let window = rasterise_window(&map, &scene, &Isometry3::identity());
        // Brute force: the smallest angle from the direction to any of many outline points.
        let corners = scene.screen.polygons()[0].vertices_m().to_vec();
        let outline: Vec<Vector3<f64>> = (0..4)
            .flat_map(|i| {
                let (a, b) = (corners[i], corners[(i + 1) % 4]);
                (0..=2000).map(move |k| (a + (b - a) * (k as f64 / 2000.0)).coords.normalize())
            })
            .collect();
        for texel in window.lit.texels().step_by(37) {
            let d = map.direction(texel);
            let brute = outline.iter().map(|p| d.angle(p)).fold(f64::INFINITY, f64::min);
            assert!((window.margin_rad(texel) - brute).abs() < 2e-4, "texel {texel}: {} vs {brute}", window.margin_rad(texel));
        }
        assert_eq!(window.margin_rad(map.texel_of(&-Vector3::y()).unwrap()), 0.0);
    }
}
