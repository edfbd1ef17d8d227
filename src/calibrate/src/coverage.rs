//! The image area a calibration's corners covered: the convex hull of every corner used.
//! Distortion polynomials are fitted where there were corners and extrapolate badly
//! beyond them, so accuracy claims (and later users of the model) are bounded by it.

/// A convex polygon in pixels (OpenCV's convention), its vertices in order of positive
/// signed area (counter-clockwise were y up), the first not repeated.
#[derive(Debug, Clone, PartialEq)]
pub struct CoveredArea {
    pub hull_px: Vec<[f64; 2]>,
    pub area_px2: f64,
    /// `area_px2` over the image's `width × height`.
    pub image_fraction: f64,
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

impl CoveredArea {
    /// The convex hull of `points` (Andrew's monotone chain); fewer than three distinct
    /// points give an empty area.
    pub fn from_points(points: &[[f64; 2]], image_width_px: u32, image_height_px: u32) -> CoveredArea {
        let mut p: Vec<[f64; 2]> = points.iter().copied().filter(|q| q[0].is_finite() && q[1].is_finite()).collect();
        p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        p.dedup();
        let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
        if p.len() >= 3 {
            for pass in 0..2 {
                let start = hull.len();
                let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 { Box::new(p.iter()) } else { Box::new(p.iter().rev()) };
                for q in iter {
                    while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], *q) <= 0.0 {
                        hull.pop();
                    }
                    hull.push(*q);
                }
                hull.pop();
            }
        }
        if hull.len() < 3 {
            hull.clear();
        }
        let area_px2 = (0..hull.len()).map(|i| cross([0.0, 0.0], hull[i], hull[(i + 1) % hull.len()])).sum::<f64>().abs() / 2.0;
        let image_px2 = f64::from(image_width_px) * f64::from(image_height_px);
        CoveredArea { hull_px: hull, area_px2, image_fraction: if image_px2 > 0.0 { area_px2 / image_px2 } else { 0.0 } }
    }

    /// Whether `p` lies inside the hull or on its boundary.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let n = self.hull_px.len();
        n >= 3 && (0..n).all(|i| cross(self.hull_px[i], self.hull_px[(i + 1) % n], p) >= 0.0)
    }

    /// The hull's bounding box: `[min_x, min_y, max_x, max_y]` (all zero when empty).
    pub fn bounds_px(&self) -> [f64; 4] {
        if self.hull_px.is_empty() {
            return [0.0; 4];
        }
        self.hull_px.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
            [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_inner_points() {
        let pts = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0], [5.0, 5.0], [2.0, 7.0], [10.0, 5.0]];
        let a = CoveredArea::from_points(&pts, 20, 10);
        assert_eq!(a.hull_px.len(), 4);
        assert!((a.area_px2 - 100.0).abs() < 1e-12);
        assert!((a.image_fraction - 0.5).abs() < 1e-12);
        assert!(a.contains([5.0, 5.0]) && a.contains([0.0, 0.0]) && a.contains([10.0, 3.0]));
        assert!(!a.contains([10.5, 5.0]) && !a.contains([-0.1, 5.0]));
        assert_eq!(a.bounds_px(), [0.0, 0.0, 10.0, 10.0]);
    }

    #[test]
    fn collinear_points_cover_nothing() {
        let a = CoveredArea::from_points(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], 10, 10);
        assert!(a.hull_px.is_empty() && a.area_px2 == 0.0 && !a.contains([1.0, 1.0]));
    }
}
