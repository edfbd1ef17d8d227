//! Renders a camera has made recently, by pose and screen content: a pose's frames
//! repeat patterns (every black frame is the same picture), and light is linear, so a
//! frame whose exposure spans two patterns is the time-weighted sum of two cached
//! renders. Keyed by exact bits (pose), the frame code and the content (frame: its drive
//! values, compared in full — far cheaper than a render), never by a tolerance, so a hit
//! returns exactly what a fresh render would. The frame code is in the key because the
//! camera sees it: the witness card in the image shows the code's cells.

use std::sync::Arc;
use nalgebra::Isometry3;
use vilcap_api::{FrameContent, ProjectorFrame};

use crate::sensor::Image;

const CAPACITY: usize = 8;

#[derive(Debug, Clone, PartialEq)]
struct Key {
    pose_bits: [u64; 7],
    /// The frame's code and content (`None`: blank).
    frame: Option<(u64, FrameKey)>,
}

#[derive(Debug, Clone, PartialEq)]
enum FrameKey {
    Uniform { drive_bits: [u32; 3], width: u32, height: u32 },
    /// Pixel frames by their buffer (same buffer, or equal drive values).
    Pixels { buffer: Arc<[f32]>, width: u32, height: u32 },
}

impl FrameKey {
    fn of(frame: &ProjectorFrame) -> (u64, FrameKey) {
        let content = match &frame.content {
            FrameContent::Uniform(v) => FrameKey::Uniform { drive_bits: v.map(f32::to_bits), width: frame.width, height: frame.height },
            FrameContent::Pixels(p) => FrameKey::Pixels { buffer: p.clone(), width: frame.width, height: frame.height },
        };
        (frame.frame_code, content)
    }
}

fn pose_bits(pose: &Isometry3<f64>) -> [u64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.coords;
    [t.x, t.y, t.z, q.x, q.y, q.z, q.w].map(f64::to_bits)
}

#[derive(Default)]
pub(super) struct RenderCache {
    entries: Vec<(Key, Arc<Image<[f64; 3]>>)>,
}

impl RenderCache {
    pub(super) fn get_or_render(
        &mut self,
        pose: &Isometry3<f64>,
        frame: Option<&ProjectorFrame>,
        render: impl FnOnce() -> Result<Image<[f64; 3]>, String>,
    ) -> Result<Arc<Image<[f64; 3]>>, String> {
        let key = Key { pose_bits: pose_bits(pose), frame: frame.map(FrameKey::of) };
        if let Some(i) = self.entries.iter().position(|(k, _)| keys_equal(k, &key)) {
            let entry = self.entries.remove(i);
            let image = entry.1.clone();
            self.entries.push(entry);
            return Ok(image);
        }
        let image = Arc::new(render()?);
        if self.entries.len() >= CAPACITY {
            self.entries.remove(0);
        }
        self.entries.push((key, image.clone()));
        Ok(image)
    }
}

fn keys_equal(a: &Key, b: &Key) -> bool {
    if a.pose_bits != b.pose_bits {
        return false;
    }
    match (&a.frame, &b.frame) {
        (None, None) => true,
        (Some((c1, _)), Some((c2, _))) if c1 != c2 => false,
        (Some((_, FrameKey::Pixels { buffer: b1, width: w1, height: h1 })), Some((_, FrameKey::Pixels { buffer: b2, width: w2, height: h2 }))) => {
            w1 == w2 && h1 == h2 && (Arc::ptr_eq(b1, b2) || b1[..] == b2[..])
        }
        (Some(x), Some(y)) => x == y,
        _ => false,
    }
}
