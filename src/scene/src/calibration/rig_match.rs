//! Does a calibration fit the rig that names it? The hash pins the bytes; this checks
//! the content against the rig file: the rig's name, cameras the rig has, images at the
//! camera's size, a screen at the projector's resolution. A rig that names a calibration
//! made for another rig (or for another camera resolution) is refused before a run.

use super::error::Fault;
use super::set::CalibrationSet;
use crate::input_error::InputErrorKind;
use crate::rig::RigFile;

impl CalibrationSet {
    pub fn check_matches_rig(&self, rig: &RigFile) -> Result<(), Fault> {
        if self.rig != rig.name {
            return Err(Fault::new(InputErrorKind::Contradiction, "rig", format!("calibration is for rig `{}`, but the rig file is `{}`", self.rig, rig.name)));
        }
        for (i, cam) in self.cameras.iter().enumerate() {
            let at = |f: Fault| f.at_index(i).under("cameras");
            let Some(spec) = rig.cameras.iter().find(|c| c.name == cam.name) else {
                let names: Vec<&str> = rig.cameras.iter().map(|c| c.name.as_str()).collect();
                return Err(at(Fault::new(InputErrorKind::Contradiction, "name", format!("camera `{}` is not in the rig (it has {})", cam.name, names.join(", ")))));
            };
            let size = (spec.width_px, spec.height_px);
            if let Some(k) = &cam.intrinsics {
                if (k.image_width_px, k.image_height_px) != size {
                    let reason = format!("intrinsics are for {} x {} px; the rig's camera is {} x {} px", k.image_width_px, k.image_height_px, size.0, size.1);
                    return Err(at(Fault::new(InputErrorKind::Contradiction, "image_width_px", reason).under("intrinsics")));
                }
            }
            if let Some(f) = &cam.flat_field {
                if (f.map.width_px, f.map.height_px) != size {
                    let reason = format!("flat field is {} x {} px; the rig's camera is {} x {} px", f.map.width_px, f.map.height_px, size.0, size.1);
                    return Err(at(Fault::new(InputErrorKind::Contradiction, "width_px", reason).under("map").under("flat_field")));
                }
            }
        }
        let projector = (rig.projector.width_px, rig.projector.height_px);
        if let Some(s) = &self.screen {
            if (s.projector_width_px, s.projector_height_px) != projector {
                let reason = format!("screen is for a {} x {} px projector; the rig's is {} x {} px", s.projector_width_px, s.projector_height_px, projector.0, projector.1);
                return Err(Fault::new(InputErrorKind::Contradiction, "projector_width_px", reason).under("screen"));
            }
        }
        if let Some(g) = &self.screen_flat_field {
            if (g.map.width_px, g.map.height_px) != projector {
                let reason = format!("screen flat field is {} x {} px; the rig's projector is {} x {} px", g.map.width_px, g.map.height_px, projector.0, projector.1);
                return Err(Fault::new(InputErrorKind::Contradiction, "width_px", reason).under("map").under("screen_flat_field"));
            }
        }
        Ok(())
    }
}
