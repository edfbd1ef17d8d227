//! Board descriptions on disk: TOML or JSON, unknown keys rejected, validated on load.

use crate::board::Board;
use crate::error::AprilTagError;
use std::path::Path;

impl Board {
    pub fn from_toml_str(text: &str) -> Result<Self, AprilTagError> {
        let board: Board = toml::from_str(text)?;
        board.validate()?;
        Ok(board)
    }

    pub fn to_toml_string(&self) -> Result<String, AprilTagError> {
        self.validate()?;
        Ok(toml::to_string(self)?)
    }

    pub fn from_json_str(text: &str) -> Result<Self, AprilTagError> {
        let board: Board = serde_json::from_str(text)?;
        board.validate()?;
        Ok(board)
    }

    pub fn to_json_string(&self) -> Result<String, AprilTagError> {
        self.validate()?;
        Ok(serde_json::to_string_pretty(self)?)
    }

    /// Reads `path`; the format follows the extension (`.toml` or `.json`).
    pub fn load(path: &Path) -> Result<Self, AprilTagError> {
        let format = Format::of(path)?;
        let text = std::fs::read_to_string(path).map_err(|source| AprilTagError::Io {
            path: path.to_owned(),
            source,
        })?;
        match format {
            Format::Toml => Self::from_toml_str(&text),
            Format::Json => Self::from_json_str(&text),
        }
    }

    /// Writes `path`; the format follows the extension (`.toml` or `.json`).
    pub fn save(&self, path: &Path) -> Result<(), AprilTagError> {
        let text = match Format::of(path)? {
            Format::Toml => self.to_toml_string()?,
            Format::Json => self.to_json_string()?,
        };
        std::fs::write(path, text).map_err(|source| AprilTagError::Io {
            path: path.to_owned(),
            source,
        })
    }
}

enum Format {
    Toml,
    Json,
}

impl Format {
    fn of(path: &Path) -> Result<Self, AprilTagError> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("toml") => Ok(Format::Toml),
            Some("json") => Ok(Format::Json),
            _ => Err(AprilTagError::UnknownBoardFormat {
                path: path.to_owned(),
            }),
        }
    }
}
