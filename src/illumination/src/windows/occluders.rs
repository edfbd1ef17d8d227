//! Boxes that block light: camera bodies, the projector's body, anything else a rig
//! puts between the object and the screen. Each is an axis-aligned box in its own
//! frame, placed by `parent_from_box`; the parent is the rig frame `W` or, for things
//! that turn with the object (a board plate, the tilt stage), the board frame `B`.

use nalgebra::{Isometry3, Point3, Vector3};

/// Rays starting this close to a box's surface, or ending this close to their target,
/// do not count as blocked (a projector's lens sits on its body's face).
pub const SURFACE_TOLERANCE_M: f64 = 1e-9;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedBox {
    pub parent_from_box: Isometry3<f64>,
    pub min_m: Vector3<f64>,
    pub max_m: Vector3<f64>,
}

impl OrientedBox {
    pub fn axis_aligned(min_m: [f64; 3], max_m: [f64; 3]) -> OrientedBox {
        OrientedBox { parent_from_box: Isometry3::identity(), min_m: min_m.into(), max_m: max_m.into() }
    }

    pub fn placed(parent_from_box: Isometry3<f64>, min_m: [f64; 3], max_m: [f64; 3]) -> OrientedBox {
        OrientedBox { parent_from_box, min_m: min_m.into(), max_m: max_m.into() }
    }

    /// The same box with its parent moved: `new_parent_from_parent · parent_from_box`.
    pub fn transformed(&self, new_parent_from_parent: &Isometry3<f64>) -> OrientedBox {
        OrientedBox { parent_from_box: new_parent_from_parent * self.parent_from_box, ..*self }
    }

    /// Centre and half-diagonal in the parent frame.
    pub fn bounding_sphere(&self) -> (Point3<f64>, f64) {
        let centre = self.parent_from_box * Point3::from((self.min_m + self.max_m) / 2.0);
        (centre, (self.max_m - self.min_m).norm() / 2.0)
    }

    /// The interval of `t` (in units of `direction`'s length) where `origin + t·direction`
    /// is inside the box (slab test, in the box's frame); `None` if the line misses it.
    pub fn line_interval(&self, origin: &Point3<f64>, direction: &Vector3<f64>) -> Option<(f64, f64)> {
        let inverse = self.parent_from_box.inverse();
        let o = inverse * origin;
        let d = inverse * direction;
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            if d[k].abs() < 1e-300 {
                if o[k] < self.min_m[k] || o[k] > self.max_m[k] {
                    return None;
                }
                continue;
            }
            let (a, b) = ((self.min_m[k] - o[k]) / d[k], (self.max_m[k] - o[k]) / d[k]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// Does the open segment from `from` to `to` pass through the box?
    pub fn blocks_segment(&self, from: &Point3<f64>, to: &Point3<f64>) -> bool {
        let d = to - from;
        let length = d.norm();
        if length <= 2.0 * SURFACE_TOLERANCE_M {
            return false;
        }
        let eps = SURFACE_TOLERANCE_M / length;
        self.line_interval(from, &d).is_some_and(|(t0, t1)| t1 > eps && t0 < 1.0 - eps)
    }
}

/// The occluders of a rig: fixed in `W`, and turning with the board in `B`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Occluders {
    pub rig: Vec<OrientedBox>,
    pub board: Vec<OrientedBox>,
}

impl Occluders {
    /// Every box in `W` at the pose `world_from_board`.
    pub fn in_rig_frame(&self, world_from_board: &Isometry3<f64>) -> Vec<OrientedBox> {
        self.rig.iter().copied().chain(self.board.iter().map(|b| b.transformed(world_from_board))).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn segments_through_beside_and_starting_on_a_box() {
        let b = OrientedBox::axis_aligned([-1.0, -1.0, -1.0], [1.0, 1.0, 0.0]);
        assert!(b.blocks_segment(&Point3::new(0.0, 0.0, -3.0), &Point3::new(0.0, 0.0, 3.0)));
        assert!(!b.blocks_segment(&Point3::new(2.0, 0.0, -3.0), &Point3::new(2.0, 0.0, 3.0)));
        // From the face z = 0 outward (a lens on its body): not blocked.
        assert!(!b.blocks_segment(&Point3::new(0.0, 0.0, 0.0), &Point3::new(0.0, 0.0, 3.0)));
        // Ending before the box.
        assert!(!b.blocks_segment(&Point3::new(0.0, 0.0, -3.0), &Point3::new(0.0, 0.0, -1.5)));
    }

    #[test]
    fn a_turned_box_blocks_where_it_was_turned_to() {
        let turn = Isometry3::from_parts(
            Translation3::new(0.0, 5.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4),
        );
        let b = OrientedBox::placed(turn, [-1.0, -0.1, -0.1], [1.0, 0.1, 0.1]);
        // The long axis now runs along (1, 1, 0) through (0, 5, 0).
        assert!(b.blocks_segment(&Point3::new(0.6, 5.6, -1.0), &Point3::new(0.6, 5.6, 1.0)));
        assert!(!b.blocks_segment(&Point3::new(0.6, 4.4, -1.0), &Point3::new(0.6, 4.4, 1.0)));
        let occ = Occluders { rig: vec![], board: vec![b] };
        let moved = occ.in_rig_frame(&Isometry3::translation(0.0, 0.0, 10.0));
        assert!(moved[0].blocks_segment(&Point3::new(0.6, 5.6, 9.0), &Point3::new(0.6, 5.6, 11.0)));
    }
}
