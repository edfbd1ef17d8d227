//! The part of the screen the projector can light, as convex planar polygons in the
//! rig frame `W`, each with its normal toward the object. A window is the set of
//! directions from the object toward these polygons, so a screen the projector covers
//! only in part has the window of the part it covers.
//!
//! Three ways to get them: the rig file's screen rectangles ([`LitScreen::from_planes`]);
//! those rectangles cut to the projector's beam, the pyramid from its centre through
//! its image's edges ([`LitScreen::in_beam`]); or a calibrated [`ScreenGeometry`], whose
//! homographies carry the projector's image (its pixel rectangle, cut at the fold on a
//! corner screen) onto each plane ([`LitScreen::from_geometry`]). With the projector's
//! centre known, screen points that an occluder shadows from the projector are dark.

use super::error::{unit_or_err, WindowsError};
use super::occluders::OrientedBox;
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Vector3};
use vilcap_scene::calibration::ScreenGeometry;
use vilcap_scene::world::{Intrinsics, ScreenPlane};

/// A convex planar polygon, counter-clockwise seen from where `normal` points.
#[derive(Debug, Clone, PartialEq)]
pub struct LitPolygon {
    vertices_m: Vec<Point3<f64>>,
    normal: Vector3<f64>,
}

/// Where a ray meets the lit screen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenHit {
    pub distance_m: f64,
    pub point_m: Point3<f64>,
    pub polygon: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LitScreen {
    polygons: Vec<LitPolygon>,
    projector_centre_m: Option<Point3<f64>>,
}

/// Newell's normal: twice the area vector of a planar polygon.
fn area_vector(vertices: &[Point3<f64>]) -> Vector3<f64> {
    (0..vertices.len()).map(|i| vertices[i].coords.cross(&vertices[(i + 1) % vertices.len()].coords)).sum()
}

impl LitPolygon {
    /// Check a polygon (≥ 3 vertices, finite, planar, convex, not degenerate) and wind it
    /// counter-clockwise about `normal_toward_object`.
    pub fn new(vertices_m: Vec<Point3<f64>>, normal_toward_object: Vector3<f64>, field: &str) -> Result<LitPolygon, WindowsError> {
        let normal = unit_or_err(&normal_toward_object, &format!("{field}.normal"))?;
        if vertices_m.len() < 3 || !vertices_m.iter().all(|v| v.coords.iter().all(|c| c.is_finite())) {
            return Err(WindowsError::invalid(field, "a polygon needs at least three finite vertices"));
        }
        let area = area_vector(&vertices_m);
        let size = vertices_m.iter().map(|v| (v - vertices_m[0]).norm()).fold(0.0, f64::max);
        if !(area.norm() > 1e-12 * size * size) || size == 0.0 {
            return Err(WindowsError::invalid(field, "the polygon has no area"));
        }
        let plane_normal = area.normalize();
        if plane_normal.dot(&normal).abs() < 1.0 - 1e-9 {
            return Err(WindowsError::invalid(field, "the normal is not perpendicular to the polygon"));
        }
        if vertices_m.iter().any(|v| (v - vertices_m[0]).dot(&plane_normal).abs() > 1e-9 * size.max(1.0)) {
            return Err(WindowsError::invalid(field, "the vertices are not in one plane"));
        }
        let mut vertices_m = vertices_m;
        if plane_normal.dot(&normal) < 0.0 {
            vertices_m.reverse();
        }
        let polygon = LitPolygon { vertices_m, normal };
        let n = polygon.vertices_m.len();
        let convex = (0..n).all(|i| {
            let (a, b, c) = (polygon.vertices_m[i], polygon.vertices_m[(i + 1) % n], polygon.vertices_m[(i + 2) % n]);
            (b - a).cross(&(c - b)).dot(&normal) >= -1e-12 * size * size
        });
        if !convex {
            return Err(WindowsError::invalid(field, "the polygon is not convex"));
        }
        Ok(polygon)
    }

    pub fn vertices_m(&self) -> &[Point3<f64>] {
        &self.vertices_m
    }

    pub fn normal(&self) -> Vector3<f64> {
        self.normal
    }

    fn contains(&self, p: &Point3<f64>) -> bool {
        let n = self.vertices_m.len();
        (0..n).all(|i| {
            let (a, b) = (self.vertices_m[i], self.vertices_m[(i + 1) % n]);
            (b - a).cross(&(p - a)).dot(&self.normal) >= 0.0
        })
    }

    /// Distance along unit `direction` to a front-side hit (the ray comes from where the
    /// normal points).
    fn hit_distance(&self, origin: &Point3<f64>, direction: &Vector3<f64>) -> Option<f64> {
        let approach = direction.dot(&self.normal);
        if !(approach < 0.0) {
            return None;
        }
        let t = (self.vertices_m[0] - origin).dot(&self.normal) / approach;
        (t > 0.0 && self.contains(&(origin + direction * t))).then_some(t)
    }
}

/// Keep the part of a convex polygon where `normal·(x − point) ≥ 0` (Sutherland–Hodgman).
fn clip(polygon: &[Point3<f64>], normal: &Vector3<f64>, point: &Point3<f64>) -> Vec<Point3<f64>> {
    let side = |p: &Point3<f64>| normal.dot(&(p - point));
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
        let (sa, sb) = (side(&a), side(&b));
        if sa >= 0.0 {
            out.push(a);
        }
        if (sa >= 0.0) != (sb >= 0.0) {
            out.push(a + (b - a) * (sa / (sa - sb)));
        }
    }
    out
}

fn plane_polygon(plane: &ScreenPlane, i: usize) -> Result<(Vec<Point3<f64>>, Vector3<f64>), WindowsError> {
    let field = format!("screen.planes[{i}]");
    if !(plane.width_m > 0.0 && plane.height_m > 0.0) {
        return Err(WindowsError::invalid(format!("{field}.width_m"), "a screen plane needs a positive width and height"));
    }
    let corners = plane.corners_m().map(Point3::from);
    Ok((corners.to_vec(), Vector3::from(plane.normal)))
}

impl LitScreen {
    /// Polygons checked as [`LitPolygon::new`] does; `projector_centre_m` (in `W`) turns on
    /// the projector-side shadow test.
    pub fn new(polygons: Vec<LitPolygon>, projector_centre_m: Option<Point3<f64>>) -> Result<LitScreen, WindowsError> {
        if polygons.is_empty() {
            return Err(WindowsError::invalid("screen", "no part of the screen is lit"));
        }
        Ok(LitScreen { polygons, projector_centre_m })
    }

    /// The whole of each rectangle.
    pub fn from_planes(planes: &[ScreenPlane]) -> Result<LitScreen, WindowsError> {
        let polygons = planes
            .iter()
            .enumerate()
            .map(|(i, p)| plane_polygon(p, i).and_then(|(v, n)| LitPolygon::new(v, n, &format!("screen.planes[{i}]"))))
            .collect::<Result<Vec<_>, _>>()?;
        LitScreen::new(polygons, None)
    }

    /// Each rectangle cut to the projector's beam: the pyramid from its centre through
    /// the edges of its `width_px × height_px` image (pinhole `k`, pixel centres at
    /// integer + 0.5, so the image spans `[0, width_px] × [0, height_px]`).
    pub fn in_beam(
        planes: &[ScreenPlane],
        world_from_projector: &Isometry3<f64>,
        k: &Intrinsics,
        width_px: u32,
        height_px: u32,
    ) -> Result<LitScreen, WindowsError> {
        if !(k.fx_px > 0.0 && k.fy_px > 0.0) || width_px == 0 || height_px == 0 {
            return Err(WindowsError::invalid("projector.intrinsics", "focal lengths and image size must be positive"));
        }
        let ray = |u: f64, v: f64| world_from_projector.rotation * Vector3::new((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
        let (w, h) = (width_px as f64, height_px as f64);
        let corners = [ray(0.0, 0.0), ray(w, 0.0), ray(w, h), ray(0.0, h)];
        let middle: Vector3<f64> = corners.iter().sum::<Vector3<f64>>() / 4.0;
        let centre = Point3::from(world_from_projector.translation.vector);
        let mut polygons = Vec::new();
        for (i, plane) in planes.iter().enumerate() {
            let (mut vertices, normal) = plane_polygon(plane, i)?;
            for c in 0..4 {
                let side = corners[c].cross(&corners[(c + 1) % 4]);
                let inward = if side.dot(&middle) < 0.0 { -side } else { side };
                vertices = clip(&vertices, &inward, &centre);
            }
            vertices = clip(&vertices, &(world_from_projector.rotation * Vector3::z()), &centre);
            if vertices.len() >= 3 && area_vector(&vertices).norm() > 1e-12 {
                polygons.push(LitPolygon::new(vertices, normal, &format!("screen.planes[{i}]"))?);
            }
        }
        if polygons.is_empty() {
            return Err(WindowsError::invalid("projector", "the projector's beam misses every screen plane"));
        }
        LitScreen::new(polygons, Some(centre))
    }

    /// The projector's image on each calibrated plane through its homography: the pixel
    /// rectangle `[−0.5, w − 0.5] × [−0.5, h − 0.5]` (pixel centres at integers), cut at
    /// the fold. A plane without a homography (a dense map only) is refused: the
    /// dense map's outline is not a polygon.
    pub fn from_geometry(g: &ScreenGeometry) -> Result<LitScreen, WindowsError> {
        g.validate().map_err(|f| WindowsError::invalid("screen_geometry", f.to_string()))?;
        let (w, h) = (g.projector_width_px as f64, g.projector_height_px as f64);
        let rectangle = [Point2::new(-0.5, -0.5), Point2::new(w - 0.5, -0.5), Point2::new(w - 0.5, h - 0.5), Point2::new(-0.5, h - 0.5)];
        let mut polygons = Vec::new();
        for (i, plane) in g.planes.iter().enumerate() {
            let field = format!("screen_geometry.planes[{i}].plane_m_from_projector_px");
            let Some(rows) = &plane.plane_m_from_projector_px else {
                return Err(WindowsError::invalid(field, "the lit outline needs the plane's homography (a dense map alone is not enough)"));
            };
            let mut pixels: Vec<Point3<f64>> = rectangle.iter().map(|p| Point3::new(p.x, p.y, 0.0)).collect();
            if let Some(fold) = &g.fold {
                // Plane 0 keeps a x + b y + c ≤ 0, plane 1 the rest.
                let [a, b, c] = fold.line_abc_projector_px;
                let sign = if i == 0 { -1.0 } else { 1.0 };
                let normal = Vector3::new(a, b, 0.0) * sign;
                let on_line = Point3::new(-a * c / (a * a + b * b), -b * c / (a * a + b * b), 0.0);
                pixels = clip(&pixels, &normal, &on_line);
            }
            if pixels.len() < 3 {
                continue;
            }
            let hm = Matrix3::from_fn(|r, c| rows[r][c]);
            let mapped: Vec<Vector3<f64>> = pixels.iter().map(|p| hm * Vector3::new(p.x, p.y, 1.0)).collect();
            let first_sign = mapped[0].z.signum();
            if mapped.iter().any(|v| !(v.z.abs() > 1e-12 * v.norm()) || v.z.signum() != first_sign) {
                return Err(WindowsError::invalid(field, "the projector's image reaches the homography's line at infinity"));
            }
            let world_from_plane = plane.world_from_plane.to_isometry();
            let vertices = mapped.iter().map(|v| world_from_plane * Point3::new(v.x / v.z, v.y / v.z, 0.0)).collect();
            polygons.push(LitPolygon::new(vertices, world_from_plane.rotation * Vector3::z(), &format!("screen_geometry.planes[{i}]"))?);
        }
        LitScreen::new(polygons, None)
    }

    pub fn polygons(&self) -> &[LitPolygon] {
        &self.polygons
    }

    pub fn projector_centre_m(&self) -> Option<Point3<f64>> {
        self.projector_centre_m
    }

    /// The nearest front-side hit of the ray from `origin` along unit `direction`.
    pub fn hit(&self, origin: &Point3<f64>, direction: &Vector3<f64>) -> Option<ScreenHit> {
        self.polygons
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.hit_distance(origin, direction).map(|t| (i, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(polygon, t)| ScreenHit { distance_m: t, point_m: origin + direction * t, polygon })
    }

    /// Is screen point `s` lit by the projector past `occluders`? (Always, without a
    /// projector centre.)
    pub fn reaches(&self, s: &Point3<f64>, occluders: &[OrientedBox]) -> bool {
        match &self.projector_centre_m {
            Some(p) => !occluders.iter().any(|b| b.blocks_segment(p, s)),
            None => true,
        }
    }

    /// The outline's edges: polygon edges not shared with another polygon (a corner
    /// screen's fold is inside the outline). An edge is shared when its midpoint lies
    /// on another polygon's edge.
    pub fn boundary_edges(&self) -> Vec<(Point3<f64>, Point3<f64>)> {
        let edges = |p: &LitPolygon| {
            let n = p.vertices_m.len();
            (0..n).map(move |i| (p.vertices_m[i], p.vertices_m[(i + 1) % n])).collect::<Vec<_>>()
        };
        let on_segment = |m: &Point3<f64>, (a, b): &(Point3<f64>, Point3<f64>)| {
            let ab = b - a;
            let t = ((m - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            (m - (a + ab * t)).norm() < 1e-9 * ab.norm().max(1.0)
        };
        let mut out = Vec::new();
        for (i, p) in self.polygons.iter().enumerate() {
            for e in edges(p) {
                let mid = Point3::from((e.0.coords + e.1.coords) / 2.0);
                let shared = self.polygons.iter().enumerate().any(|(j, q)| j != i && edges(q).iter().any(|f| on_segment(&mid, f)));
                if !shared {
                    out.push(e);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vilcap_scene::calibration::{Fold, Pose, ScreenPlane as CalibratedPlane, SCREEN_FORMAT_VERSION};
    use vilcap_scene::world::{rotation_from_forward_up, ScreenSpec};
    use nalgebra::{Translation3, UnitQuaternion};

    fn screen_spec(shape: &str) -> ScreenSpec {
        ScreenSpec {
            shape: shape.into(),
            width_m: 1.22,
            height_m: 0.91,
            corner_angle_deg: 90.0,
            centre_m: [0.0, 1.0, 0.0],
            normal: [0.0, -1.0, 0.0],
            up: [0.0, 0.0, 1.0],
            reflectance_fraction: [0.8; 3],
            texture_amplitude_fraction: 0.0,
            texture_scale_m: 0.01,
            brdf: "lambertian".into(),
            spreading_width_m: 0.0,
        }
    }

    #[test]
    fn a_ray_hits_the_front_of_the_rectangle_only() {
        let s = LitScreen::from_planes(&screen_spec("plane").planes()).unwrap();
        let hit = s.hit(&Point3::origin(), &Vector3::y()).unwrap();
        assert!((hit.distance_m - 1.0).abs() < 1e-12);
        assert!(s.hit(&Point3::origin(), &Vector3::new(0.62, 1.0, 0.0).normalize()).is_none(), "beyond the edge");
        assert!(s.hit(&Point3::new(0.0, 2.0, 0.0), &-Vector3::y()).is_none(), "from behind");
        assert_eq!(s.boundary_edges().len(), 4);
    }

    #[test]
    fn a_corner_screens_fold_is_not_part_of_its_outline() {
        let s = LitScreen::from_planes(&screen_spec("corner").planes()).unwrap();
        assert_eq!(s.polygons().len(), 2);
        assert_eq!(s.boundary_edges().len(), 6);
    }

    #[test]
    fn the_beam_cuts_the_rectangle_to_the_projectors_image() {
        // A projector 2 m in front of the screen on its axis, throwing a 0.8 × 0.6 m image.
        let r = rotation_from_forward_up([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]).unwrap();
        let pose = Isometry3::from_parts(Translation3::new(0.0, -1.0, 0.0), UnitQuaternion::from_rotation_matrix(&r));
        let (w, h) = (800u32, 600u32);
        let k = Intrinsics { fx_px: 2000.0, fy_px: 2000.0, cx_px: 400.0, cy_px: 300.0 };
        let s = LitScreen::in_beam(&screen_spec("plane").planes(), &pose, &k, w, h).unwrap();
        let v = s.polygons()[0].vertices_m();
        let xs: Vec<f64> = v.iter().map(|p| p.x).collect();
        let zs: Vec<f64> = v.iter().map(|p| p.z).collect();
        let span = |c: &[f64]| c.iter().cloned().fold(f64::MIN, f64::max) - c.iter().cloned().fold(f64::MAX, f64::min);
        assert!((span(&xs) - 0.8).abs() < 1e-12 && (span(&zs) - 0.6).abs() < 1e-12, "{v:?}");
        // A wide beam leaves the whole rectangle.
        let wide = Intrinsics { fx_px: 200.0, fy_px: 200.0, cx_px: 400.0, cy_px: 300.0 };
        let s = LitScreen::in_beam(&screen_spec("plane").planes(), &pose, &wide, w, h).unwrap();
        assert_eq!(s.polygons()[0].vertices_m().len(), 4);
        assert!(s.reaches(&Point3::new(0.0, 1.0, 0.0), &[]));
        let blocker = OrientedBox::axis_aligned([-0.1, 0.0, -0.1], [0.1, 0.1, 0.1]);
        assert!(!s.reaches(&Point3::new(0.0, 1.0, 0.0), &[blocker]));
    }

    #[test]
    fn calibrated_planes_carry_the_pixel_rectangle_and_split_at_the_fold() {
        // 1 mm per pixel, pixel (0, 0) at the plane's origin; fold at x = 99.5.
        let h = [[0.001, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 1.0]];
        let plane = |t: [f64; 3]| CalibratedPlane {
            world_from_plane: Pose { rotation_wxyz: [1.0, 0.0, 0.0, 0.0], translation_m: t },
            plane_m_from_projector_px: Some(h),
        };
        let g = ScreenGeometry {
            format_version: SCREEN_FORMAT_VERSION,
            projector_width_px: 200,
            projector_height_px: 100,
            planes: vec![plane([0.0, 0.0, 1.0]), plane([0.0, 0.0, 1.5])],
            fold: Some(Fold { line_abc_projector_px: [1.0, 0.0, -99.5] }),
            dense_map: None,
        };
        let s = LitScreen::from_geometry(&g).unwrap();
        let xs = |i: usize| s.polygons()[i].vertices_m().iter().map(|p| p.x).collect::<Vec<_>>();
        assert!(xs(0).iter().all(|&x| x <= 0.0995 + 1e-12) && xs(0).iter().any(|&x| (x + 0.0005).abs() < 1e-12));
        assert!(xs(1).iter().all(|&x| x >= 0.0995 - 1e-12) && xs(1).iter().any(|&x| (x - 0.1995).abs() < 1e-12));
        let mut no_h = g.clone();
        no_h.planes[1].plane_m_from_projector_px = None;
        assert!(LitScreen::from_geometry(&no_h).is_err());
    }

    #[test]
    fn bad_polygons_are_refused_by_name() {
        let square = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(1.0, 1.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
        assert!(LitPolygon::new(square.clone(), Vector3::z(), "p").is_ok());
        let e = LitPolygon::new(square.clone(), Vector3::x(), "p").unwrap_err();
        assert!(e.to_string().contains("perpendicular"), "{e}");
        let mut dart = square.clone();
        dart[2] = Point3::new(0.3, 0.3, 0.0);
        assert!(LitPolygon::new(dart, Vector3::z(), "p").unwrap_err().to_string().contains("convex"));
        assert!(LitPolygon::new(square, Vector3::zeros(), "p").unwrap_err().to_string().starts_with("p.normal"));
    }
}
