//! Screen geometry: the 3-D point `s(p)` in the rig frame `W`, in metres, for every
//! projector pixel `p` (pixel centres at integer coordinates). One plane, or two on a
//! corner screen split by the fold; each plane has its pose and, for the planar method,
//! a homography from projector pixels to plane metres. A dense map (sidecar, channels
//! X, Y, Z, NaN where a pixel misses the screen) may refine or replace the homographies.
//! Nothing is ever interpolated across the fold.

use super::error::{all_finite, check_version, Fault};
use super::pose::Pose;
use super::sidecar::SidecarMap;
use crate::input_error::InputErrorKind;
use nalgebra::{Point2, Point3, Vector3};
use serde::{Deserialize, Serialize};

pub const SCREEN_FORMAT_VERSION: u32 = 1;
pub const SCREEN_MAP_CHANNELS: &[&str] = &["X", "Y", "Z"];

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScreenPlane {
    /// Plane frame: x, y in the screen surface, z its normal toward the object.
    pub world_from_plane: Pose,
    /// `H`, row by row: `(X, Y, W)ᵀ = H (x_px, y_px, 1)ᵀ`, plane point `(X/W, Y/W, 0)` in m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane_m_from_projector_px: Option<[[f64; 3]; 3]>,
}

/// The fold of a corner screen as a line in projector pixels, `a x + b y + c = 0`:
/// plane 0 where `a x + b y + c ≤ 0`, plane 1 where it is positive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fold {
    pub line_abc_projector_px: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScreenGeometry {
    pub format_version: u32,
    pub projector_width_px: u32,
    pub projector_height_px: u32,
    pub planes: Vec<ScreenPlane>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fold: Option<Fold>,
    /// Projector pixel → `s(p)` in `W`, metres; at the projector's resolution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dense_map: Option<SidecarMap>,
}

impl ScreenGeometry {
    pub fn validate(&self) -> Result<(), Fault> {
        check_version(self.format_version, SCREEN_FORMAT_VERSION, "screen")?;
        if self.projector_width_px == 0 || self.projector_height_px == 0 {
            return Err(Fault::invalid("projector_width_px", "projector resolution must be positive"));
        }
        match (self.planes.len(), &self.fold) {
            (1, None) | (2, Some(_)) => {}
            (1, Some(_)) => return Err(Fault::new(InputErrorKind::Contradiction, "fold", "a one-plane screen has no fold")),
            (2, None) => return Err(Fault::new(InputErrorKind::MissingKey, "fold", "a corner screen (two planes) needs its fold")),
            (n, _) => return Err(Fault::invalid("planes", format!("a screen has one or two planes, not {n}"))),
        }
        if let Some(fold) = &self.fold {
            let [a, b, _] = fold.line_abc_projector_px;
            all_finite("line_abc_projector_px", &fold.line_abc_projector_px).map_err(|f| f.under("fold"))?;
            if a == 0.0 && b == 0.0 {
                return Err(Fault::invalid("line_abc_projector_px", "a and b are both zero: not a line").under("fold"));
            }
        }
        for (i, plane) in self.planes.iter().enumerate() {
            let at = |f: Fault| f.at_index(i).under("planes");
            plane.world_from_plane.validate().map_err(|f| at(f.under("world_from_plane")))?;
            match &plane.plane_m_from_projector_px {
                Some(h) => {
                    let key = "plane_m_from_projector_px";
                    all_finite(key, &h.concat()).map_err(at)?;
                    let det = super::matrix::to_matrix(h).determinant();
                    if !(det.abs() > 0.0) {
                        return Err(at(Fault::invalid(key, "homography is singular")));
                    }
                }
                None if self.dense_map.is_none() => {
                    return Err(at(Fault::new(InputErrorKind::MissingKey, "plane_m_from_projector_px", "a plane needs its homography unless a dense_map is given")));
                }
                None => {}
            }
        }
        if let Some(map) = &self.dense_map {
            map.validate(SCREEN_MAP_CHANNELS).map_err(|f| f.under("dense_map"))?;
            if (map.width_px, map.height_px) != (self.projector_width_px, self.projector_height_px) {
                return Err(Fault::new(InputErrorKind::Contradiction, "width_px", "dense map is not at the projector's resolution").under("dense_map"));
            }
        }
        Ok(())
    }

    /// Which plane projector pixel `p` lands on.
    pub fn plane_of(&self, p: Point2<f64>) -> usize {
        match &self.fold {
            Some(f) => {
                let [a, b, c] = f.line_abc_projector_px;
                usize::from(a * p.x + b * p.y + c > 0.0)
            }
            None => 0,
        }
    }

    /// `s(p)` in `W`, metres. The dense map wins where it has a value: bilinear between
    /// the four surrounding samples when all are on `p`'s plane and hit the screen, else
    /// the nearest sample on `p`'s plane; the homography otherwise.
    pub fn screen_point_m(&self, p: Point2<f64>) -> Option<Point3<f64>> {
        let plane = self.plane_of(p);
        if let Some(point) = self.dense_map.as_ref().and_then(|m| self.sample_dense_map(m, p, plane)) {
            return Some(point);
        }
        let pl = self.planes.get(plane)?;
        let h = super::matrix::to_matrix(pl.plane_m_from_projector_px.as_ref()?);
        let v: Vector3<f64> = h * Vector3::new(p.x, p.y, 1.0);
        if !(v.z.abs() > f64::EPSILON * v.norm()) {
            return None;
        }
        let on_plane = Point3::new(v.x / v.z, v.y / v.z, 0.0);
        Some(pl.world_from_plane.to_isometry() * on_plane)
    }

    fn sample_dense_map(&self, map: &SidecarMap, p: Point2<f64>, plane: usize) -> Option<Point3<f64>> {
        let sample = |x: i64, y: i64| -> Option<Vector3<f64>> {
            if x < 0 || y < 0 || self.plane_of(Point2::new(x as f64, y as f64)) != plane {
                return None;
            }
            let (x, y) = (x as u32, y as u32);
            let v = Vector3::new(map.sample(0, x, y)? as f64, map.sample(1, x, y)? as f64, map.sample(2, x, y)? as f64);
            v.iter().all(|c| c.is_finite()).then_some(v)
        };
        let (x0, y0) = (p.x.floor() as i64, p.y.floor() as i64);
        let (tx, ty) = (p.x - x0 as f64, p.y - y0 as f64);
        if let (Some(a), Some(b), Some(c), Some(d)) = (sample(x0, y0), sample(x0 + 1, y0), sample(x0, y0 + 1), sample(x0 + 1, y0 + 1)) {
            let v = a * (1.0 - tx) * (1.0 - ty) + b * tx * (1.0 - ty) + c * (1.0 - tx) * ty + d * tx * ty;
            return Some(Point3::from(v));
        }
        sample(p.x.round() as i64, p.y.round() as i64).map(Point3::from)
    }
}
