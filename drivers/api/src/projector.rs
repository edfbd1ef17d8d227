//! Projectors: show a frame, blank, and say when it was presented.

use crate::clock::ClockTime;
use crate::error::DeviceResult;
use crate::lifecycle::Lifecycle;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// What a projector frame holds, in drive values in [0, 1] per primary.
/// The GPU-texture form arrives with the wgpu outputs; CPU forms are enough for the
/// plain simulators and keep this crate free of a GPU dependency.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameContent {
    /// Every pixel the same drive value.
    Uniform([f32; 3]),
    /// Row-major RGB drive values, `width × height × 3`.
    Pixels(Arc<[f32]>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct ProjectorFrame {
    /// The small code each pattern carries, so a grabbed frame can be matched to it.
    pub frame_code: u64,
    pub width: u32,
    pub height: u32,
    pub content: FrameContent,
}

impl ProjectorFrame {
    /// Mean drive value per primary (what a diffuse object sees of a uniform screen).
    pub fn mean_drive(&self) -> [f32; 3] {
        match &self.content {
            FrameContent::Uniform(v) => *v,
            FrameContent::Pixels(p) => {
                let mut sum = [0f64; 3];
                for px in p.chunks_exact(3) {
                    for c in 0..3 {
                        sum[c] += px[c] as f64;
                    }
                }
                let n = (p.len() / 3).max(1) as f64;
                [(sum[0] / n) as f32, (sum[1] / n) as f32, (sum[2] / n) as f32]
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PresentationSource {
    /// The platform reported the flip (a presentation timestamp).
    Platform,
    /// Estimated from the submit time and the refresh period.
    Estimated,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Presentation {
    /// `None` when the projector was blanked.
    pub frame_code: Option<u64>,
    pub presented_at: ClockTime,
    pub source: PresentationSource,
}

pub trait ProjectorRead {
    fn resolution(&self) -> (u32, u32);
    fn refresh_hz(&self) -> f64;
    fn last_presentation(&self) -> Option<Presentation>;
    /// Whether the output is black now.
    fn is_blank(&self) -> bool;
}

pub trait Projector: ProjectorRead + Lifecycle {
    /// Show a frame; returns once it is on the output, with when that was.
    fn show(&mut self, frame: &ProjectorFrame) -> DeviceResult<Presentation>;
    fn blank(&mut self) -> DeviceResult<Presentation>;
}

impl<T: ProjectorRead + ?Sized> ProjectorRead for Box<T> {
    fn resolution(&self) -> (u32, u32) {
        (**self).resolution()
    }
    fn refresh_hz(&self) -> f64 {
        (**self).refresh_hz()
    }
    fn last_presentation(&self) -> Option<Presentation> {
        (**self).last_presentation()
    }
    fn is_blank(&self) -> bool {
        (**self).is_blank()
    }
}

impl<T: Projector + ?Sized> Projector for Box<T> {
    fn show(&mut self, frame: &ProjectorFrame) -> DeviceResult<Presentation> {
        (**self).show(frame)
    }
    fn blank(&mut self) -> DeviceResult<Presentation> {
        (**self).blank()
    }
}
