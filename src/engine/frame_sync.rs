//! Projector–camera sync: every grabbed frame is checked against the frame code of the
//! pattern it should show (vilcap-api `frame_code`; the rig's `[sync]` says where the
//! code is shown and seen), and the projector's latency is measured at bring-up.
//!
//! A frame whose code is the previous pattern's (late), another code, or too weak to
//! read (an exposure that saw two patterns) is never averaged in: the engine journals
//! it as rejected and grabs again, up to the rig's `max_regrabs`; then the pose fails.

use std::collections::BTreeMap;
use vilcap_api::{read_code, CodeCheck, CodeView, Frame, FrameCodeLayout};
use vilcap_scene::rig::RigFile;

/// The rig's `[sync]`, ready to check frames.
#[derive(Debug, Clone)]
pub struct FrameSync {
    pub layout: FrameCodeLayout,
    /// Per camera name.
    pub views: BTreeMap<String, CodeView>,
    pub min_contrast: f64,
    pub max_regrabs: u32,
}

/// What one frame's check found.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameVerdict {
    pub check: CodeCheck,
    pub seen_code: u32,
    pub min_contrast: f64,
}

impl FrameVerdict {
    pub fn accepted(&self) -> bool {
        self.check == CodeCheck::Shown
    }
    /// A short name for journals: shown, late, other, unclear.
    pub fn name(&self) -> &'static str {
        match self.check {
            CodeCheck::Shown => "shown",
            CodeCheck::Previous => "late",
            CodeCheck::Other { .. } => "other",
            CodeCheck::Unclear { .. } => "unclear",
        }
    }
}

impl FrameSync {
    /// `None` when the rig has no `[sync]` (frames are then not checked).
    pub fn from_rig(rig: &RigFile) -> Result<Option<FrameSync>, String> {
        let Some(spec) = &rig.sync else { return Ok(None) };
        let layout = spec.layout((rig.projector.width_px, rig.projector.height_px)).map_err(|e| format!("[sync]: {e}"))?;
        let mut views = BTreeMap::new();
        for cam in &rig.cameras {
            let view = spec
                .view(&cam.name, (cam.width_px, cam.height_px))
                .ok_or_else(|| format!("[sync.cameras.{}] is missing", cam.name))?
                .map_err(|e| format!("[sync.cameras.{}]: {e}", cam.name))?;
            views.insert(cam.name.clone(), view);
        }
        Ok(Some(FrameSync { layout, views, min_contrast: spec.min_contrast_fraction, max_regrabs: spec.max_regrabs }))
    }

    /// The witness card in `camera`'s frames (ROI at `roi_origin`): the box around its
    /// cells, in the frame's pixels. Not part of the scene, so not part of a pose's result.
    pub fn card_in_frame(&self, camera: &str, roi_origin: (u32, u32)) -> Option<vilcap_api::PixelRect> {
        let cells = &self.views.get(camera)?.cells;
        let x0 = cells.iter().map(|c| c.x).min()?;
        let y0 = cells.iter().map(|c| c.y).min()?;
        let x1 = cells.iter().map(|c| c.x + c.width).max()?;
        let y1 = cells.iter().map(|c| c.y + c.height).max()?;
        let (x, y) = (x0.saturating_sub(roi_origin.0), y0.saturating_sub(roi_origin.1));
        let (ex, ey) = (x1.saturating_sub(roi_origin.0), y1.saturating_sub(roi_origin.1));
        (ex > x && ey > y).then_some(vilcap_api::PixelRect { x, y, width: ex - x, height: ey - y })
    }

    /// Check a frame of `camera` (ROI at `roi_origin` on its sensor) against the plan's
    /// `frame_code`.
    pub fn check(&self, camera: &str, frame: &Frame, roi_origin: (u32, u32), frame_code: u64) -> Result<FrameVerdict, String> {
        let view = self.views.get(camera).ok_or_else(|| format!("[sync] has no view for camera {camera}"))?;
        let reading = read_code(frame, view, roi_origin).map_err(|e| format!("{camera}: reading the frame code: {e}"))?;
        let check = reading.check(&self.layout, frame_code, self.min_contrast);
        Ok(FrameVerdict { check, seen_code: reading.value, min_contrast: reading.min_contrast() })
    }
}
