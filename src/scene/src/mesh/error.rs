//! Every way a mesh can be refused, each naming where: the file and line for text
//! formats, the element and its index for binary PLY, the vertex, triangle or edge for
//! a fault found by validation (which sees a `Mesh`, not a file: `in_file` adds the
//! file when a caller validates what it loaded).

use crate::input_error::{InputError, InputErrorKind, Location};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("{file}: cannot read: {reason}")]
    Io { file: String, reason: String },

    /// The extension or header names a format we do not read.
    #[error("{file}: {reason}")]
    Format { file: String, reason: String },

    /// A text line (OBJ, PLY header or ascii body) we cannot parse. `line` is 1-based.
    #[error("{file}:{line}: {reason}")]
    Syntax { file: String, line: usize, reason: String },

    /// A binary element we cannot read (truncated, bad count). `index` is 0-based.
    #[error("{file}: {element} {index}: {reason}")]
    Element { file: String, element: String, index: usize, reason: String },

    #[error("vertex {vertex}: {attribute} {value:?} is not finite")]
    NonFinite { vertex: usize, attribute: &'static str, value: Vec<f64> },

    #[error("triangle {triangle}: vertex index {index} is out of range (the mesh has {vertex_count} vertices)")]
    IndexOutOfRange { triangle: usize, index: u32, vertex_count: usize },

    /// An attribute array whose length is not the vertex count (one index per corner
    /// for all attributes is the mesh's contract).
    #[error("{attribute} has {len} entries but the mesh has {vertex_count} vertices")]
    AttributeLength { attribute: &'static str, len: usize, vertex_count: usize },

    #[error("edge {edge:?} is shared by {} triangles {triangles:?} (a surface edge has at most 2)", triangles.len())]
    NonManifoldEdge { edge: [u32; 2], triangles: Vec<usize> },

    #[error("the mesh has no texture coordinates, but surface maps are parameterised by UV; give a mesh with UVs (OBJ `vt`, PLY `u v`/`s t`)")]
    MissingUvs,

    #[error("the mesh has no triangles{}", if *after_repair { " left after removing degenerate and duplicate ones" } else { "" })]
    Empty { after_repair: bool },

    /// A parameter of a mesh operation (perturbation) out of its range.
    #[error("{field}: {reason}")]
    InvalidSpec { field: &'static str, reason: String },

    /// A validation fault of a mesh loaded from `file`.
    #[error("{file}: {source}")]
    InFile { file: String, source: Box<MeshError> },
}

impl MeshError {
    pub fn in_file(self, file: impl Into<String>) -> Self {
        match self {
            // Those already carry it.
            e @ (MeshError::Io { .. }
            | MeshError::Format { .. }
            | MeshError::Syntax { .. }
            | MeshError::Element { .. }
            | MeshError::InFile { .. }) => e,
            e => MeshError::InFile { file: file.into(), source: Box::new(e) },
        }
    }

    /// The input-fault category, so the binary maps a mesh fault to the same exit codes
    /// as every other input file.
    pub fn kind(&self) -> InputErrorKind {
        match self {
            MeshError::Io { .. } => InputErrorKind::Io,
            MeshError::Format { .. } | MeshError::Syntax { .. } | MeshError::Element { .. } => InputErrorKind::Syntax,
            MeshError::MissingUvs => InputErrorKind::MissingKey,
            MeshError::NonManifoldEdge { .. } => InputErrorKind::Contradiction,
            MeshError::Empty { .. } => InputErrorKind::Limit,
            MeshError::InFile { source, .. } => source.kind(),
            MeshError::NonFinite { .. }
            | MeshError::InvalidSpec { .. }
            | MeshError::IndexOutOfRange { .. }
            | MeshError::AttributeLength { .. } => InputErrorKind::InvalidValue,
        }
    }
}

impl From<MeshError> for InputError {
    fn from(e: MeshError) -> Self {
        let kind = e.kind();
        let (file, location, reason) = match &e {
            MeshError::Io { file, reason } | MeshError::Format { file, reason } => (file.clone(), None, reason.clone()),
            MeshError::Syntax { file, line, reason } => {
                (file.clone(), Some(Location { line: *line, column: 1 }), reason.clone())
            }
            MeshError::Element { file, element, index, reason } => {
                (file.clone(), None, format!("{element} {index}: {reason}"))
            }
            MeshError::InFile { file, source } => (file.clone(), None, source.to_string()),
            other => ("<mesh>".to_string(), None, other.to_string()),
        };
        InputError::new(kind, file, reason).at(location)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_faults_become_input_errors_with_file_line_and_kind() {
        let e = MeshError::Syntax { file: "a.obj".into(), line: 7, reason: "`v`: `x` is not a number".into() };
        let ie: InputError = e.into();
        assert_eq!(ie.to_string(), "a.obj:7:1: `v`: `x` is not a number [syntax]");
        let ie: InputError = MeshError::MissingUvs.in_file("b.ply").into();
        assert_eq!(ie.kind, InputErrorKind::MissingKey);
        assert!(ie.to_string().starts_with("b.ply: the mesh has no texture coordinates"), "{ie}");
        // Errors that already name their file are not wrapped twice.
        let io = MeshError::Io { file: "c.obj".into(), reason: "gone".into() };
        assert_eq!(io.clone().in_file("other"), io);
    }
}
