//! The frame code's light in the twin, from the rig file's `[sync]` (where the cells
//! are on the projector and where each camera sees the card) and `[world.witness]`
//! (how bright the card is): the cells the baffle intercepts, their light in the flare,
//! and the card drawn into each camera's image (mod.rs, "The frame code's light").

use super::build::TwinWorldError;
use vilcap_api::{CodeView, FrameCodeLayout};
use vilcap_scene::calibration::{Channel, ProjectorResponse};
use vilcap_scene::rig::RigFile;
use vilcap_scene::world::World;
use vilcap_twin::rig::InterceptedRect;

/// What the twin needs of the frame code: its cells, the card, and each camera's view.
#[derive(Debug, Clone, PartialEq)]
pub struct CodeLight {
    /// The cells in the engine's (full-resolution) projector pixels.
    pub layout: FrameCodeLayout,
    /// Per rig camera (by index): where it sees the card's cells, sensor pixels.
    pub views: Vec<Option<CodeView>>,
    /// The card's radiance under a lit cell at full drive, in the twin cameras' units.
    pub card_radiance_rel: f64,
    /// The projector's own mixing for the card's light (`[world.projector] mixing_rel`:
    /// the card is grey, so the screen's per-channel reflectance is not in it).
    pub card_mixing_rel: [[f64; 3]; 3],
}

/// The rig's code light; `None` when the rig has no `[sync]` (no code is shown).
pub fn code_light(rig: &RigFile, world: &World) -> Result<Option<CodeLight>, TwinWorldError> {
    let Some(sync) = &rig.sync else { return Ok(None) };
    let invalid = |field: &str, reason: String| TwinWorldError::Invalid { rig: rig.name.clone(), field: field.into(), reason };
    let witness = world.spec.witness.as_ref().ok_or_else(|| invalid("world.witness", "a rig with [sync] needs the card the frame code lights".into()))?;
    let layout = sync.layout((rig.projector.width_px, rig.projector.height_px)).map_err(|e| invalid("sync", e.to_string()))?;
    let views = rig
        .cameras
        .iter()
        .map(|c| sync.view(&c.name, (c.width_px, c.height_px)).transpose().map_err(|e| invalid(&format!("sync.cameras.{}", c.name), e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Some(CodeLight { layout, views, card_radiance_rel: witness.card_radiance_rel, card_mixing_rel: world.spec.projector.mixing_rel }))
}

impl CodeLight {
    /// The cells in a projector decimated by `decimation` (coarse pixel = d × d real
    /// ones): fractional where a cell's edge cuts a coarse pixel.
    pub fn intercepted(&self, decimation: u32) -> Vec<InterceptedRect> {
        let d = decimation.max(1) as f64;
        self.layout
            .cells
            .iter()
            .map(|c| InterceptedRect {
                x0_px: c.x as f64 / d,
                y0_px: c.y as f64 / d,
                x1_px: (c.x + c.width) as f64 / d,
                y1_px: (c.y + c.height) as f64 / d,
            })
            .collect()
    }

    /// Each cell's share of all the projector's pixels (for the flare's mean).
    pub fn cell_shares(&self, projector_px: (u32, u32)) -> Vec<f64> {
        let n = projector_px.0 as f64 * projector_px.1 as f64;
        self.layout.cells.iter().map(|c| c.area_px() as f64 / n).collect()
    }

    /// Drive per cell: the frame's code while the code light is on, else dark.
    pub fn cell_drives(&self, frame_code: Option<u64>) -> Vec<f32> {
        match frame_code {
            Some(code) => self.layout.cell_drives(code),
            None => vec![0.0; self.layout.cells.len()],
        }
    }

    /// The card's radiance per camera channel under a cell at drive `d` (every primary):
    /// `card_radiance_rel · (M g(d) + M leak)`, the leak where the black switch is on.
    pub fn card_radiance(&self, response: &ProjectorResponse, black_leak_rel: Option<[f64; 3]>, d: f32) -> [f64; 3] {
        let channels = [Channel::Red, Channel::Green, Channel::Blue];
        let leak = black_leak_rel.unwrap_or([0.0; 3]);
        let primary: [f64; 3] = std::array::from_fn(|k| response.forward(channels[k], d as f64) + leak[k]);
        let m = &self.card_mixing_rel;
        std::array::from_fn(|r| self.card_radiance_rel * (m[r][0] * primary[0] + m[r][1] * primary[1] + m[r][2] * primary[2]))
    }

    /// Draw the card over camera `camera`'s image (row-major, `width` wide): each view
    /// cell's whole rectangle shows the card's radiance for that cell's drive, hiding
    /// what is behind it.
    pub fn paint_card(&self, camera: usize, width_px: u32, radiance: &mut [[f64; 3]], card_of_cell: impl Fn(usize) -> [f64; 3]) {
        let Some(Some(view)) = self.views.get(camera) else { return };
        let w = width_px as usize;
        for (i, cell) in view.cells.iter().enumerate() {
            let value = card_of_cell(i);
            for y in cell.y as usize..(cell.y + cell.height) as usize {
                let row = y * w;
                let (a, b) = (row + cell.x as usize, row + (cell.x + cell.width) as usize);
                if b <= radiance.len() {
                    radiance[a..b].fill(value);
                }
            }
        }
    }
}
