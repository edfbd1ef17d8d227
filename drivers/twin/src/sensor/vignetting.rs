//! The twin's lens fall-off: one radial flat field for every image it makes (the rig's
//! cameras and the printed-target shots), `V(u) = 1 − v · r² / r²_corner`, r from the
//! sensor's centre, `v` the loss at the farthest corner.

/// `V` at sensor pixel (col, row) of a `width × height` sensor.
pub fn radial_flat_field(vignetting_at_corner: f64, width_px: u32, height_px: u32, col: u32, row: u32) -> f64 {
    let (cx, cy) = ((width_px as f64 - 1.0) / 2.0, (height_px as f64 - 1.0) / 2.0);
    let corner_r2 = (cx * cx + cy * cy).max(1e-12);
    let (dx, dy) = (col as f64 - cx, row as f64 - cy);
    1.0 - vignetting_at_corner * (dx * dx + dy * dy) / corner_r2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_at_the_centre_and_down_by_the_loss_at_the_corners() {
        assert_eq!(radial_flat_field(0.2, 5, 3, 2, 1), 1.0);
        for (c, r) in [(0, 0), (4, 0), (0, 2), (4, 2)] {
            assert!((radial_flat_field(0.2, 5, 3, c, r) - 0.8).abs() < 1e-15);
        }
        assert_eq!(radial_flat_field(0.0, 5, 3, 0, 0), 1.0);
    }
}
