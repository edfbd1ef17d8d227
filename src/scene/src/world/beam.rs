//! The two shapes the geometric checks compare: the object's bounding sphere and the
//! projector's beam.
//!
//! The beam is approximated by the pyramid from the projector's centre through the
//! four corners of its image (the pinhole intrinsics), cut at the depth of the
//! screen's farthest corner along the projector's axis. The true beam stops at the
//! screen, which lies within that depth, so the pyramid contains it. The sphere test is
//! the usual conservative one: the sphere is clear only if it lies wholly outside one
//! of the pyramid's six planes. It never passes a sphere that touches the pyramid; it
//! may refuse one that is outside it but within its radius of an edge or a corner
//! (outside two planes at once, wholly outside neither).

use super::projector::Intrinsics;
use super::screen::ScreenPlane;
use crate::mesh::Mesh;
use nalgebra::{Isometry3, Point3, Vector3};

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoundingSphere {
    pub centre_m: [f64; 3],
    pub radius_m: f64,
}

impl BoundingSphere {
    /// Centred on the bounding box's centre, through the farthest vertex (not the
    /// smallest sphere, but within a factor √3 of it and cheap).
    pub fn of(mesh: &Mesh) -> Option<BoundingSphere> {
        let centre = mesh.bounding_box()?.centre_m();
        let c = Vector3::from(centre);
        let radius_m = mesh.positions_m.iter().map(|p| (Vector3::from(*p) - c).norm()).fold(0.0, f64::max);
        Some(BoundingSphere { centre_m: centre, radius_m })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Beam {
    pub world_from_projector: Isometry3<f64>,
    /// Unit inward normals of the four side planes, in the projector's frame.
    side_normals: [Vector3<f64>; 4],
    /// Depth along the projector's +z of the screen's farthest corner.
    pub far_depth_m: f64,
}

impl Beam {
    pub fn new(world_from_projector: Isometry3<f64>, k: &Intrinsics, width_px: u32, height_px: u32, screen: &[ScreenPlane]) -> Beam {
        let ray = |u: f64, v: f64| Vector3::new((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
        let (w, h) = (width_px as f64, height_px as f64);
        let corners = [ray(0.0, 0.0), ray(w, 0.0), ray(w, h), ray(0.0, h)];
        let middle: Vector3<f64> = corners.iter().sum::<Vector3<f64>>() / 4.0;
        let side_normals = std::array::from_fn(|i| {
            let n = corners[i].cross(&corners[(i + 1) % 4]).normalize();
            if n.dot(&middle) < 0.0 {
                -n
            } else {
                n
            }
        });
        let inverse = world_from_projector.inverse();
        let far_depth_m = screen
            .iter()
            .flat_map(|p| p.corners_m())
            .map(|c| (inverse * Point3::from(c)).z)
            .fold(f64::NEG_INFINITY, f64::max);
        Beam { world_from_projector, side_normals, far_depth_m }
    }

    /// Whether a sphere (centre in `W`) may touch the beam (module doc).
    pub fn may_touch(&self, centre_world_m: [f64; 3], radius_m: f64) -> bool {
        let p = self.world_from_projector.inverse() * Point3::from(centre_world_m);
        if p.z < -radius_m || p.z > self.far_depth_m + radius_m {
            return false;
        }
        self.side_normals.iter().all(|n| n.dot(&p.coords) >= -radius_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn beam() -> Beam {
        // At the origin looking along +z (identity), 90° across both ways, screen at z = 2.
        let k = Intrinsics { fx_px: 50.0, fy_px: 50.0, cx_px: 50.0, cy_px: 50.0 };
        let screen = ScreenPlane {
            centre_m: [0.0, 0.0, 2.0],
            x_axis: [1.0, 0.0, 0.0],
            y_axis: [0.0, -1.0, 0.0],
            normal: [0.0, 0.0, -1.0],
            width_m: 4.0,
            height_m: 4.0,
        };
        Beam::new(Isometry3::identity(), &k, 100, 100, &[screen])
    }

    #[test]
    fn spheres_inside_outside_and_beyond_the_screen() {
        let b = beam();
        assert_eq!(b.far_depth_m, 2.0);
        assert!(b.may_touch([0.0, 0.0, 1.0], 0.01), "on the axis");
        assert!(b.may_touch([1.05, 0.0, 1.0], 0.1), "crossing a side plane");
        assert!(!b.may_touch([1.5, 0.0, 1.0], 0.1), "beside the beam");
        assert!(!b.may_touch([0.0, 0.0, 2.5], 0.1), "behind the screen");
        assert!(!b.may_touch([0.0, 0.0, -0.5], 0.1), "behind the projector");
    }

    #[test]
    fn the_bounding_sphere_reaches_every_vertex() {
        let m = crate::mesh::builtin::uv_sphere(0.05, 16, 8);
        let s = BoundingSphere::of(&m).unwrap();
        assert!(s.radius_m >= 0.05 - 1e-12 && s.radius_m < 0.051, "{s:?}");
        assert!(BoundingSphere::of(&Mesh::default()).is_none());
    }
}
