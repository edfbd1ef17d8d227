//! Cube maps unfolded as a cross (HDRShop's layouts, as Debevec's probes are published):
//! the inside of a cube seen from its centre, the front face in the middle, every face
//! seen from inside (not mirrored), square faces of F × F pixels.
//!
//! ```text
//! vertical cross (3F × 4F)        horizontal cross (4F × 3F)
//!     . U .                           . U . .
//!     L F R                           L F R B
//!     . D .                           . D . .
//!     . B .
//! ```
//! Each face is (centre, right, down) in the Debevec frame (debevec_frame.rs: +y up,
//! forward −z, +x right); face coordinates fa, fb ∈ [−1, 1] grow to the face's right
//! and downward, and the pixel's direction is `centre + fa·right + fb·down`:
//!
//! | face      | centre | right | down | note |
//! |-----------|--------|-------|------|------|
//! | F front   | −z     | +x    | −y   | upright |
//! | R right   | +x     | +z    | −y   | upright |
//! | L left    | −x     | −z    | −y   | upright |
//! | U up      | +y     | +x    | −z   | its bottom edge meets F's top |
//! | D down    | −y     | +x    | +z   | its top edge meets F's bottom |
//! | B back, vertical cross   | +z | +x | +y | below D, upside down (its top meets D's bottom) |
//! | B back, horizontal cross | +z | −x | −y | right of R, upright |
//!
//! Cells marked `.` are not part of the map and are never read. The inverse picks the
//! face whose centre is nearest the direction (the largest |component|; ties, on cube
//! edges, go to the first face in the table, and both faces give the same point there).

use super::debevec_frame::{debevec_from_probe, probe_from_debevec};

/// Which unfolding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cross {
    Vertical,
    Horizontal,
}

struct Face {
    /// Cell of the cross: (column, row) in units of F.
    cell: (usize, usize),
    centre: [f64; 3],
    right: [f64; 3],
    down: [f64; 3],
}

const fn face(cell: (usize, usize), centre: [f64; 3], right: [f64; 3], down: [f64; 3]) -> Face {
    Face { cell, centre, right, down }
}

const FRONT: Face = face((1, 1), [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]);
const RIGHT: Face = face((2, 1), [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]);
const LEFT: Face = face((0, 1), [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]);
const UP: Face = face((1, 0), [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
const DOWN: Face = face((1, 2), [0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
const BACK_VERTICAL: Face = face((1, 3), [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
const BACK_HORIZONTAL: Face = face((3, 1), [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]);

impl Cross {
    /// (columns, rows) of the cross in face units.
    pub(crate) fn cells(self) -> (usize, usize) {
        match self {
            Cross::Vertical => (3, 4),
            Cross::Horizontal => (4, 3),
        }
    }

    fn faces(self) -> [&'static Face; 6] {
        let back = match self {
            Cross::Vertical => &BACK_VERTICAL,
            Cross::Horizontal => &BACK_HORIZONTAL,
        };
        [&FRONT, &RIGHT, &LEFT, &UP, &DOWN, back]
    }

    /// The probe-frame direction of image point (s, t) (s rightward, t downward, both
    /// in [0, 1]); `None` in the cells that are not faces.
    pub(crate) fn direction(self, s: f64, t: f64) -> Option<[f64; 3]> {
        let (cols, rows) = self.cells();
        let (x, y) = (s * cols as f64, t * rows as f64);
        // The far edges (s = 1 or t = 1) belong to the last cell.
        let col = (x.floor().max(0.0) as usize).min(cols - 1);
        let row = (y.floor().max(0.0) as usize).min(rows - 1);
        let face = self.faces().into_iter().find(|f| f.cell == (col, row))?;
        let fa = 2.0 * (x - col as f64) - 1.0;
        let fb = 2.0 * (y - row as f64) - 1.0;
        let d: [f64; 3] = std::array::from_fn(|i| face.centre[i] + fa * face.right[i] + fb * face.down[i]);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        Some(probe_from_debevec(d.map(|c| c / len)))
    }

    /// The image point (s, t) of probe-frame direction `d` (any length > 0).
    pub(crate) fn image_point(self, d: [f64; 3]) -> (f64, f64) {
        let (face, fa, fb) = self.face_of(d);
        let (cols, rows) = self.cells();
        (
            (face.cell.0 as f64 + (fa + 1.0) / 2.0) / cols as f64,
            (face.cell.1 as f64 + (fb + 1.0) / 2.0) / rows as f64,
        )
    }

    /// The face coordinates (fa, fb) ∈ [−1, 1]² of direction `d` on its face, and the
    /// face's cell (column, row) in the cross.
    pub(crate) fn face_coordinates(self, d: [f64; 3]) -> (f64, f64, (usize, usize)) {
        let (face, fa, fb) = self.face_of(d);
        (fa, fb, face.cell)
    }

    fn face_of(self, d: [f64; 3]) -> (&'static Face, f64, f64) {
        let d = debevec_from_probe(d);
        let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        let faces = self.faces();
        let mut best = faces[0];
        for f in faces {
            if dot(f.centre) > dot(best.centre) {
                best = f;
            }
        }
        let along = dot(best.centre);
        let fa = (dot(best.right) / along).clamp(-1.0, 1.0);
        let fb = (dot(best.down) / along).clamp(-1.0, 1.0);
        (best, fa, fb)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    /// The centre of cell (col, row) as an image point.
    fn cell_centre(cross: Cross, col: usize, row: usize) -> (f64, f64) {
        let (cols, rows) = cross.cells();
        ((col as f64 + 0.5) / cols as f64, (row as f64 + 0.5) / rows as f64)
    }

    #[test]
    fn face_centres_point_along_the_documented_probe_axes() {
        // Probe frame: front = +x, up = +z, right of the picture = −y, back = −x.
        for cross in [Cross::Vertical, Cross::Horizontal] {
            let at = |col, row| {
                let (s, t) = cell_centre(cross, col, row);
                cross.direction(s, t).expect("a face")
            };
            assert!(close(at(1, 1), [1.0, 0.0, 0.0]), "{cross:?} front");
            assert!(close(at(2, 1), [0.0, -1.0, 0.0]), "{cross:?} right");
            assert!(close(at(0, 1), [0.0, 1.0, 0.0]), "{cross:?} left");
            assert!(close(at(1, 0), [0.0, 0.0, 1.0]), "{cross:?} up");
            assert!(close(at(1, 2), [0.0, 0.0, -1.0]), "{cross:?} down");
            assert_eq!(cross.direction(0.01, 0.01), None, "{cross:?}: the corner cell is empty");
        }
        let (s, t) = cell_centre(Cross::Vertical, 1, 3);
        assert!(close(Cross::Vertical.direction(s, t).expect("back"), [-1.0, 0.0, 0.0]));
        let (s, t) = cell_centre(Cross::Horizontal, 3, 1);
        assert!(close(Cross::Horizontal.direction(s, t).expect("back"), [-1.0, 0.0, 0.0]));
    }

    #[test]
    fn the_vertical_back_face_is_upside_down_and_the_horizontal_one_upright() {
        // A point near the top of the back face's cell looks downward in the world in the
        // vertical cross (it continues the down face), upward in the horizontal cross.
        let v = Cross::Vertical.direction(0.5, 3.1 / 4.0).expect("back");
        assert!(v[2] < -0.5, "vertical back, top of cell: {v:?}");
        let h = Cross::Horizontal.direction(3.5 / 4.0, 1.1 / 3.0).expect("back");
        assert!(h[2] > 0.5, "horizontal back, top of cell: {h:?}");
    }

    #[test]
    fn shared_edges_of_neighbouring_cells_give_the_same_directions() {
        // Walking across a cell border inside the cross must not jump: the folding is
        // continuous wherever two face cells touch.
        for cross in [Cross::Vertical, Cross::Horizontal] {
            let (cols, rows) = cross.cells();
            let eps = 1e-9;
            for k in 1..20 {
                let f = k as f64 / 20.0;
                for col in 0..cols {
                    for row in 0..rows {
                        // Vertical border at x = col + 1, point at height row + f.
                        let x = (col + 1) as f64;
                        let y = row as f64 + f;
                        let left = cross.direction((x - eps) / cols as f64, y / rows as f64);
                        let right = cross.direction((x + eps) / cols as f64, y / rows as f64);
                        if let (Some(a), Some(b)) = (left, right) {
                            assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-6), "{cross:?} {col},{row}");
                        }
                        let x = col as f64 + f;
                        let y = (row + 1) as f64;
                        let up = cross.direction(x / cols as f64, (y - eps) / rows as f64);
                        let down = cross.direction(x / cols as f64, (y + eps) / rows as f64);
                        if let (Some(a), Some(b)) = (up, down) {
                            assert!((0..3).all(|i| (a[i] - b[i]).abs() < 1e-6), "{cross:?} {col},{row}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn image_point_inverts_direction() {
        for cross in [Cross::Vertical, Cross::Horizontal] {
            let (cols, rows) = cross.cells();
            for i in 0..(cols * 10) {
                for j in 0..(rows * 10) {
                    let (s, t) = ((i as f64 + 0.37) / (cols * 10) as f64, (j as f64 + 0.61) / (rows * 10) as f64);
                    let Some(d) = cross.direction(s, t) else { continue };
                    let (s2, t2) = cross.image_point(d);
                    assert!((s2 - s).abs() < 1e-12 && (t2 - t).abs() < 1e-12, "{cross:?} ({s},{t}) -> ({s2},{t2})");
                }
            }
        }
    }
}
