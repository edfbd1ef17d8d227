//! A photo set imported after the fact: a folder (its stills by file name) or a list (in
//! the order given). Frames are decoded one at a time as they are asked for, so a set of
//! hundreds of raws never sits in memory at once; headers (EXIF only) suffice to match
//! the set to a plan first.

use crate::error::StillError;
use crate::listing::{default_extensions, list_stills};
use crate::load::{read, read_header, still_from_bytes, FrameTiming, LoadOptions, StillFrame, StillHeader};
use crate::matcher::{match_to_steps, ExposureTolerance, MatchError, PlannedStill, StepMatch};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Where an import's files come from.
#[derive(Debug, Clone, PartialEq)]
pub enum PhotoSource {
    /// The stills directly in a folder (by extension: DEFAULT_EXTENSIONS), in file-name order.
    Dir(PathBuf),
    /// These files, in this order.
    Files(Vec<PathBuf>),
}

impl From<&Path> for PhotoSource {
    fn from(p: &Path) -> Self {
        PhotoSource::Dir(p.into())
    }
}

impl From<PathBuf> for PhotoSource {
    fn from(p: PathBuf) -> Self {
        PhotoSource::Dir(p)
    }
}

impl From<Vec<PathBuf>> for PhotoSource {
    fn from(v: Vec<PathBuf>) -> Self {
        PhotoSource::Files(v)
    }
}

/// Matching an import to a plan fails either reading a file or pairing it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ImportError {
    #[error(transparent)]
    Still(#[from] StillError),
    #[error(transparent)]
    Match(#[from] MatchError),
}

#[derive(Debug, Clone)]
pub struct PhotoSet {
    files: Vec<PathBuf>,
    options: LoadOptions,
    next: usize,
}

impl PhotoSet {
    pub fn import(source: impl Into<PhotoSource>, options: LoadOptions) -> Result<Self, StillError> {
        let files = match source.into() {
            PhotoSource::Dir(dir) => list_stills(&dir, &default_extensions())?,
            PhotoSource::Files(files) => files,
        };
        Ok(PhotoSet { files, options, next: 0 })
    }

    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Every file's EXIF, in order; the first file that cannot be read (or that the use
    /// refuses) is the error.
    pub fn headers(&self) -> Result<Vec<StillHeader>, StillError> {
        self.files.iter().map(|p| read_header(p, &self.options)).collect()
    }

    /// The headers paired with plan steps (see [`crate::matcher`] for the rules).
    pub fn match_to_steps(&self, steps: &[PlannedStill], tolerance: ExposureTolerance) -> Result<Vec<StepMatch>, ImportError> {
        let headers = self.headers()?;
        Ok(match_to_steps(&headers, steps, tolerance)?)
    }

    /// Decodes the file at `position` (sequence number `position + 1`).
    pub fn load(&self, position: usize) -> Result<StillFrame, StillError> {
        let path = self.files.get(position).ok_or_else(|| StillError::Io {
            path: PathBuf::new(),
            message: format!("position {position} is past the {} files of the set", self.files.len()),
        })?;
        let bytes = read(path)?;
        still_from_bytes(path, &bytes, &self.options, FrameTiming { sequence_number: position as u64 + 1, ..FrameTiming::default() })
    }
}

/// Frames in order; an error for one file does not end the iteration.
impl Iterator for PhotoSet {
    type Item = Result<StillFrame, StillError>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.next >= self.files.len() {
            return None;
        }
        let item = self.load(self.next);
        self.next += 1;
        Some(item)
    }
}
