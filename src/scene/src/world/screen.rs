//! `[world.screen]`: the surface the projector lights and the object sees as its light.
//!
//! A `plane` screen is one rectangle `width_m × height_m` centred on `centre_m`, facing
//! along `normal` (toward the object), its height along `up`. A `corner` screen is two
//! such rectangles (each `width_m × height_m`) meeting at a vertical fold through
//! `centre_m` along `up`; `normal` is the bisector of the two walls' normals, and the
//! walls open toward it with `corner_angle_deg` between them (90: a room corner).

use super::frame::rotation_from_normal_up;
use nalgebra::{Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScreenShape {
    Plane,
    Corner,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScreenSpec {
    /// `plane` or `corner`; strings so a wrong word is an invalid value, not syntax.
    #[serde(default = "plane")]
    pub shape: String,
    #[serde(default = "width")]
    pub width_m: f64,
    #[serde(default = "height")]
    pub height_m: f64,
    /// Corner screens only: the angle between the walls, in (0, 180).
    #[serde(default = "right_angle")]
    pub corner_angle_deg: f64,
    pub centre_m: [f64; 3],
    pub normal: [f64; 3],
    #[serde(default = "z_up")]
    pub up: [f64; 3],
    /// Diffuse reflectance per camera channel, in [0, 1].
    #[serde(default = "grey")]
    pub reflectance_fraction: [f64; 3],
    /// Relative spread of the reflectance about its mean (a printed or woven texture).
    #[serde(default)]
    pub texture_amplitude_fraction: f64,
    /// Size of the texture's features.
    #[serde(default = "texture_scale")]
    pub texture_scale_m: f64,
    /// The screen's BRDF; only `lambertian` is defined.
    #[serde(default = "lambertian")]
    pub brdf: String,
    /// Width (1-σ) of the light spreading inside the screen's surface; switched by
    /// `light_paths.screen_spreading`.
    #[serde(default = "spreading_width")]
    pub spreading_width_m: f64,
}

fn plane() -> String {
    "plane".into()
}
fn width() -> f64 {
    1.22
}
fn height() -> f64 {
    0.91
}
fn right_angle() -> f64 {
    90.0
}
pub(crate) fn z_up() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn grey() -> [f64; 3] {
    [0.8; 3]
}
fn texture_scale() -> f64 {
    0.01
}
fn lambertian() -> String {
    "lambertian".into()
}
fn spreading_width() -> f64 {
    0.002
}

/// One planar rectangle of the screen in `W`: points `centre_m + a x_axis + b y_axis`
/// for |a| ≤ width_m/2, |b| ≤ height_m/2; `normal = x_axis × y_axis` faces the object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScreenPlane {
    pub centre_m: [f64; 3],
    pub x_axis: [f64; 3],
    pub y_axis: [f64; 3],
    pub normal: [f64; 3],
    pub width_m: f64,
    pub height_m: f64,
}

impl ScreenPlane {
    pub fn corners_m(&self) -> [[f64; 3]; 4] {
        let c = Vector3::from(self.centre_m);
        let x = Vector3::from(self.x_axis) * (self.width_m / 2.0);
        let y = Vector3::from(self.y_axis) * (self.height_m / 2.0);
        [c - x - y, c + x - y, c + x + y, c - x + y].map(|v| [v.x, v.y, v.z])
    }
}

impl ScreenSpec {
    /// The shape, for a checked spec (an unknown word reads as `plane`).
    pub fn shape(&self) -> ScreenShape {
        if self.shape == "corner" {
            ScreenShape::Corner
        } else {
            ScreenShape::Plane
        }
    }

    pub fn corner_angle_rad(&self) -> f64 {
        self.corner_angle_deg.to_radians()
    }

    /// `world_from_screen`: +z the normal, +y up; `None` for a normal parallel to up.
    pub fn rotation(&self) -> Option<Rotation3<f64>> {
        rotation_from_normal_up(self.normal, self.up)
    }

    /// The planes: one for `plane`; for `corner` the left wall then the right (seen
    /// from the object), each hinged on the fold.
    pub fn planes(&self) -> Vec<ScreenPlane> {
        let Some(r) = self.rotation() else { return Vec::new() };
        let arr = |v: Vector3<f64>| [v.x, v.y, v.z];
        let centre = Point3::from(self.centre_m);
        match self.shape() {
            ScreenShape::Plane => vec![ScreenPlane {
                centre_m: self.centre_m,
                x_axis: arr(r * Vector3::x()),
                y_axis: arr(r * Vector3::y()),
                normal: arr(r * Vector3::z()),
                width_m: self.width_m,
                height_m: self.height_m,
            }],
            ScreenShape::Corner => {
                // Each wall turns by (180° − angle)/2 about the fold from the flat screen,
                // its free edge toward the object.
                let turn = (std::f64::consts::PI - self.corner_angle_rad()) / 2.0;
                [-1.0, 1.0]
                    .iter()
                    .map(|&side: &f64| {
                        let local = Rotation3::from_axis_angle(&Vector3::y_axis(), -side * turn);
                        let x = r * local * Vector3::x();
                        let n = r * local * Vector3::z();
                        let c = centre + x * (side * self.width_m / 2.0);
                        ScreenPlane {
                            centre_m: [c.x, c.y, c.z],
                            x_axis: arr(x),
                            y_axis: arr(r * Vector3::y()),
                            normal: arr(n),
                            width_m: self.width_m,
                            height_m: self.height_m,
                        }
                    })
                    .collect()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(shape: &str) -> ScreenSpec {
        let text = format!("shape = \"{shape}\"\ncentre_m = [0.0, 1.0, 0.0]\nnormal = [0.0, -1.0, 0.0]\n");
        toml::from_str(&text).unwrap()
    }

    #[test]
    fn defaults_and_a_plane() {
        let s = spec("plane");
        assert_eq!((s.width_m, s.height_m, s.brdf.as_str()), (1.22, 0.91, "lambertian"));
        let p = s.planes();
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].corners_m()[0], [-0.61, 1.0, -0.455]);
    }

    #[test]
    fn a_right_angle_corner_has_walls_at_45_degrees_meeting_at_the_fold() {
        let p = spec("corner").planes();
        assert_eq!(p.len(), 2);
        let n = |i: usize| Vector3::from(p[i].normal);
        assert!((n(0).dot(&n(1))).abs() < 1e-12, "walls at 90°");
        // Both face the object (−y) and the fold edge of each is at the centre.
        for (i, wall) in p.iter().enumerate() {
            assert!(n(i).y < -0.7, "{:?}", wall.normal);
            let fold = Vector3::from(wall.centre_m) - Vector3::from(wall.x_axis) * ((i as f64 * 2.0 - 1.0) * 0.61);
            assert!((fold - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12, "{fold:?}");
            // The free edges come toward the object (smaller y than the fold).
            assert!(wall.centre_m[1] < 1.0);
        }
    }
}
