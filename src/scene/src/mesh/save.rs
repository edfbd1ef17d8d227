//! Saving a mesh to a file, the format chosen by the caller (the extension is not
//! trusted to say ascii or binary PLY). Written to a temporary file and renamed, so a
//! crash never leaves half a mesh where a reader expects a whole one.

use super::error::MeshError;
use super::geometry::Mesh;
use super::obj_write::write_obj;
use super::ply_write::{write_ply, PlyEncoding};
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    Obj,
    Ply(PlyEncoding),
}

/// The encoded bytes of `mesh` in `format`.
pub fn encode_mesh(mesh: &Mesh, format: MeshFormat, comment: &str) -> Vec<u8> {
    match format {
        MeshFormat::Obj => write_obj(mesh, comment).into_bytes(),
        MeshFormat::Ply(encoding) => write_ply(mesh, encoding, comment),
    }
}

/// Write `mesh` to `path`; returns the bytes written (callers hash them).
pub fn save_mesh(path: &Path, mesh: &Mesh, format: MeshFormat, comment: &str) -> Result<Vec<u8>, MeshError> {
    let file = path.display().to_string();
    let bytes = encode_mesh(mesh, format, comment);
    let mut tmp_name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    tmp_name.push(".partial");
    let tmp = path.with_file_name(tmp_name);
    std::fs::write(&tmp, &bytes).map_err(|e| MeshError::Io { file: file.clone(), reason: e.to_string() })?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        MeshError::Io { file, reason: format!("cannot move the written file into place: {e}") }
    })?;
    Ok(bytes)
}
