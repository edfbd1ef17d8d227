//! The frame in which Debevec's light-probe layouts (angular map, cube crosses) are
//! defined, and its rotation into the probe frame `P` of convention.rs.
//!
//! Debevec frame `D` (right-handed, as in OpenGL's camera): **+y up**, the image centre
//! ("straight forward") along **−z**, **+x to the right** of the picture.
//!
//! `P` is +z up with its lat-long image centre (u = 0.5) along +x. The proper rotation
//! that takes D's up to P's up and D's forward to P's front is
//! ```text
//! P = (−D_z, −D_x, D_y)          D = (−P_y, P_z, −P_x)
//! ```
//! so the right of a Debevec picture (+x_D) is −y_P (lat-long u = 0.25). It is a
//! rotation (determinant +1), not a mirror: the world keeps its handedness. Seen as
//! pictures, a lat-long probe of convention.rs is therefore the mirror of what the
//! angular map shows (convention.rs says why the lat-long image is mirrored).

pub(crate) fn probe_from_debevec(d: [f64; 3]) -> [f64; 3] {
    [-d[2], -d[0], d[1]]
}

pub(crate) fn debevec_from_probe(p: [f64; 3]) -> [f64; 3] {
    [-p[1], p[2], -p[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_maps_are_inverse_and_a_proper_rotation() {
        let columns = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(probe_from_debevec);
        let [a, b, c] = columns;
        let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1])
            + c[0] * (a[1] * b[2] - a[2] * b[1]);
        assert_eq!(det, 1.0);
        let d = [0.3, -0.4, 0.5];
        assert_eq!(debevec_from_probe(probe_from_debevec(d)), d);
        // Forward and up land where the note says.
        assert_eq!(probe_from_debevec([0.0, 0.0, -1.0]), [1.0, 0.0, 0.0]);
        assert_eq!(probe_from_debevec([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        assert_eq!(probe_from_debevec([1.0, 0.0, 0.0]), [0.0, -1.0, 0.0]);
    }
}
