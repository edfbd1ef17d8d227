//! The rig file's `[sync]`: where the projector shows the frame code and where each
//! camera sees it (vilcap-api's `frame_code` has the scheme). Real and simulated rigs
//! alike: the engine checks every grabbed frame against it.
//!
//! ```toml
//! [sync]
//! code_bits = 8                       # 2 × 8 cells, one lit per bit
//! projector_first_cell_px = [8, 8]    # top-left of cell 0, projector pixels
//! projector_cell_size_px = [16, 16]
//! projector_cell_step_px = [20, 0]    # from one cell to the next
//! lit_drive_fraction = 1.0            # drive of a lit cell (default 1)
//! min_contrast_fraction = 0.9         # weakest bit still trusted (default 0.9)
//! max_regrabs = 2                     # re-grabs of a late frame before the pose fails
//!
//! [sync.cameras.cam0]                 # where cam0 sees the witness card's cells
//! first_cell_px = [16, 16]
//! cell_size_px = [12, 12]
//! cell_step_px = [16, 0]
//! ```

use crate::input_error::{find_key, InputError, InputErrorKind};
use crate::rig::RigFile;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use vilcap_api::{CodeView, FrameCodeError, FrameCodeLayout, PixelRect};

fn default_lit_drive() -> f64 {
    1.0
}
fn default_min_contrast() -> f64 {
    0.9
}
fn default_max_regrabs() -> u32 {
    2
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncSpec {
    pub code_bits: u32,
    pub projector_first_cell_px: [u32; 2],
    pub projector_cell_size_px: [u32; 2],
    pub projector_cell_step_px: [u32; 2],
    #[serde(default = "default_lit_drive")]
    pub lit_drive_fraction: f64,
    #[serde(default = "default_min_contrast")]
    pub min_contrast_fraction: f64,
    #[serde(default = "default_max_regrabs")]
    pub max_regrabs: u32,
    /// Per rig camera, keyed by its name: every camera needs one.
    pub cameras: BTreeMap<String, SyncCameraSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SyncCameraSpec {
    pub first_cell_px: [u32; 2],
    pub cell_size_px: [u32; 2],
    pub cell_step_px: [u32; 2],
}

impl SyncSpec {
    fn cell_count(&self) -> usize {
        2 * self.code_bits.min(16) as usize
    }

    /// The projector's cells (checked by `RigFile::parse`).
    pub fn layout(&self, projector_px: (u32, u32)) -> Result<FrameCodeLayout, FrameCodeError> {
        let cells = PixelRect::row(self.cell_count(), self.projector_first_cell_px, self.projector_cell_size_px, self.projector_cell_step_px);
        FrameCodeLayout::new(self.code_bits, cells, self.lit_drive_fraction as f32, projector_px)
    }

    /// Where camera `name` sees the cells; `None` for a camera the table does not name.
    pub fn view(&self, name: &str, sensor_px: (u32, u32)) -> Option<Result<CodeView, FrameCodeError>> {
        let c = self.cameras.get(name)?;
        Some(CodeView::new(self.code_bits, PixelRect::row(self.cell_count(), c.first_cell_px, c.cell_size_px, c.cell_step_px), sensor_px))
    }
}

/// Check `[sync]` against the rig's projector and cameras.
pub(crate) fn check_sync(sync: &SyncSpec, rig: &RigFile, text: &str, source: &str) -> Result<(), InputError> {
    let fault = |table: &str, key: &str, kind, reason: String| {
        InputError::new(kind, source, reason).at(find_key(text, table, key, 0)).field(format!("{table}.{key}"))
    };
    if !(sync.min_contrast_fraction > 0.0 && sync.min_contrast_fraction < 1.0) {
        return Err(fault("sync", "min_contrast_fraction", InputErrorKind::InvalidValue, format!("{} is not in (0, 1)", sync.min_contrast_fraction)));
    }
    let projector = (rig.projector.width_px, rig.projector.height_px);
    sync.layout(projector).map_err(|e| {
        let key = match e {
            FrameCodeError::Bits(_) => "code_bits",
            FrameCodeError::Drive(_) => "lit_drive_fraction",
            _ => "projector_first_cell_px",
        };
        fault("sync", key, InputErrorKind::InvalidValue, format!("on the {} × {} projector: {e}", projector.0, projector.1))
    })?;
    for cam in &rig.cameras {
        let table = format!("sync.cameras.{}", cam.name);
        match sync.view(&cam.name, (cam.width_px, cam.height_px)) {
            None => {
                return Err(InputError::new(
                    InputErrorKind::MissingKey,
                    source,
                    format!("camera `{}` has no [{table}]: every camera must see the frame code", cam.name),
                )
                .at(find_key(text, "sync", "code_bits", 0))
                .field(table))
            }
            Some(Err(e)) => {
                return Err(fault(&table, "first_cell_px", InputErrorKind::InvalidValue, format!("on the {} × {} sensor: {e}", cam.width_px, cam.height_px)))
            }
            Some(Ok(_)) => {}
        }
    }
    if let Some(name) = sync.cameras.keys().find(|n| rig.camera(n).is_none()) {
        return Err(InputError::new(InputErrorKind::UnknownKey, source, format!("[sync.cameras.{name}] names no camera of this rig"))
            .at(find_key(text, &format!("sync.cameras.{name}"), "first_cell_px", 0))
            .field(format!("sync.cameras.{name}")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWIN: &str = include_str!("../../../calibration/twin/rig.toml");

    fn parse(edit: impl Fn(&str) -> String) -> Result<RigFile, InputError> {
        RigFile::parse(&edit(TWIN), "rig.toml")
    }

    #[test]
    fn the_twin_rig_has_a_layout_and_a_view_per_camera() {
        let rig = parse(|t| t.to_string()).unwrap();
        let sync = rig.sync.as_ref().unwrap();
        let layout = sync.layout((1024, 768)).unwrap();
        assert_eq!(layout.cells.len(), 16);
        assert_eq!(layout.cells[15], PixelRect { x: 240, y: 0, width: 16, height: 16 });
        let view = sync.view("cam0", (1024, 768)).unwrap().unwrap();
        assert_eq!(view.cells[1], PixelRect { x: 22, y: 8, width: 12, height: 12 });
        assert_eq!((sync.max_regrabs, sync.min_contrast_fraction), (2, 0.9));
    }

    #[test]
    fn cells_off_the_projector_are_refused_naming_the_field() {
        let e = parse(|t| t.replace("projector_first_cell_px = [0, 0]", "projector_first_cell_px = [900, 0]")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("sync.projector_first_cell_px"));
        assert!(e.reason.contains("outside the 1024 × 768"), "{e}");
    }

    #[test]
    fn overlapping_cells_and_bad_bit_counts_are_refused() {
        let e = parse(|t| t.replace("projector_cell_step_px = [16, 0]", "projector_cell_step_px = [8, 0]")).unwrap_err();
        assert!(e.reason.contains("overlap"), "{e}");
        let e = parse(|t| t.replace("code_bits = 8", "code_bits = 17")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("sync.code_bits"));
    }

    #[test]
    fn every_camera_needs_a_view_and_every_view_a_camera() {
        let e = parse(|t| t.replace("[sync.cameras.cam0]", "[sync.cameras.cam9]")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("sync.cameras.cam0"));
        assert!(e.reason.contains("must see the frame code"), "{e}");
        let e = parse(|t| t.replace("first_cell_px = [8, 8]", "first_cell_px = [1000, 8]")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("sync.cameras.cam0.first_cell_px"));
    }

    #[test]
    fn a_contrast_bound_outside_zero_to_one_is_refused() {
        let e = parse(|t| t.replace("max_regrabs = 2", "max_regrabs = 2\nmin_contrast_fraction = 1.5")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("sync.min_contrast_fraction"));
    }

    #[test]
    fn a_twin_rig_with_sync_needs_its_witness_card() {
        let e = parse(|t| t.replace("[world.witness]\ncard_radiance_rel = 0.5", "")).unwrap_err();
        assert!(e.reason.contains("[world.witness]"), "{e}");
    }
}
