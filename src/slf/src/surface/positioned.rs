//! One partial SLF per camera position. A camera position sees the probe through its
//! own windows (image-formation.md, "Composing windows across camera positions"), so
//! the images taken from it sample one part of the illumination: the full SLF under the
//! probe is the sum of the parts, each fitted from its own position's images only.

use std::collections::BTreeMap;

use super::error::SlfError;
use super::{SurfaceLightField, VertexView};

pub struct PositionedField<F> {
    make: Box<dyn Fn() -> Result<F, SlfError> + Send>,
    parts: BTreeMap<String, F>,
    images: u64,
}

impl<F: SurfaceLightField> PositionedField<F> {
    /// `make` builds an empty field for a position seen for the first time.
    pub fn new(make: impl Fn() -> Result<F, SlfError> + Send + 'static) -> Self {
        PositionedField { make: Box::new(make), parts: BTreeMap::new(), images: 0 }
    }

    pub fn incorporate(&mut self, camera_position: &str, view: &VertexView) -> Result<(), SlfError> {
        if !self.parts.contains_key(camera_position) {
            self.parts.insert(camera_position.to_string(), (self.make)()?);
        }
        self.parts.get_mut(camera_position).expect("inserted above").incorporate(view)?;
        self.images += 1;
        Ok(())
    }

    /// Everything so far as the SLF file stores it, its sequence the images taken in (so
    /// a resumed run that took the same images in writes the same file). `None` before
    /// any image (there is no geometry to write yet).
    pub fn snapshot(&mut self) -> Result<Option<crate::format::SlfSnapshot>, SlfError> {
        let Some(first) = self.parts.values().next() else { return Ok(None) };
        let geometry = first.geometry().snapshot();
        let mut parts = Vec::new();
        for (camera_position, field) in self.parts.iter_mut() {
            parts.push(crate::format::PartSnapshot { camera_position: camera_position.clone(), model: field.snapshot_model()? });
        }
        Ok(Some(crate::format::SlfSnapshot { sequence: self.images, images: self.images, geometry, parts }))
    }

    pub fn finish(&mut self) -> Result<(), SlfError> {
        self.parts.values_mut().try_for_each(|p| p.finish())
    }

    pub fn positions(&self) -> impl Iterator<Item = &str> {
        self.parts.keys().map(|k| k.as_str())
    }

    pub fn part_mut(&mut self, camera_position: &str) -> Option<&mut F> {
        self.parts.get_mut(camera_position)
    }

    /// The sum over positions; `None` when no position has data toward `eye_m` (a
    /// position without data there contributes nothing: its windows were not lit).
    pub fn radiance(&mut self, vertex: usize, eye_m: [f64; 3]) -> Option<[f64; 3]> {
        let mut sum: Option<[f64; 3]> = None;
        for part in self.parts.values_mut() {
            if let Some(v) = part.radiance(vertex, eye_m) {
                let s = sum.get_or_insert([0.0; 3]);
                for c in 0..3 {
                    s[c] += v[c];
                }
            }
        }
        sum
    }
}
