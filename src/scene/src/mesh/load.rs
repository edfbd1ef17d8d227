//! Choosing a loader by extension, and what every loader returns.

use super::error::MeshError;
use super::geometry::Mesh;
use super::{obj, ply};
use std::path::Path;

/// A mesh as loaded, with what the loader ignored or changed (an `o` line, a dropped
/// attribute) so a person can see why the mesh is not quite the file.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedMesh {
    pub mesh: Mesh,
    /// The file as given, for later error messages.
    pub file: String,
    pub notes: Vec<String>,
}

/// Load an OBJ (`.obj`) or PLY (`.ply`) file; the extension decides, case-insensitively.
pub fn load_mesh(path: &Path) -> Result<LoadedMesh, MeshError> {
    let file = path.display().to_string();
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let read = || std::fs::read(path).map_err(|e| MeshError::Io { file: file.clone(), reason: e.to_string() });
    match ext.as_deref() {
        Some("obj") => {
            let bytes = read()?;
            // OBJ is ASCII in practice; a stray Latin-1 byte in a comment must not refuse it.
            let text = String::from_utf8_lossy(&bytes);
            obj::parse_obj(&text, &file)
        }
        Some("ply") => ply::parse_ply(&read()?, &file),
        other => Err(MeshError::Format {
            file: file.clone(),
            reason: format!(
                "unknown mesh extension {}; expected .obj or .ply",
                other.map(|e| format!("`.{e}`")).unwrap_or_else(|| "(none)".into())
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_extension_and_a_missing_file_are_named() {
        let e = load_mesh(Path::new("/nonexistent/x.stl")).unwrap_err();
        assert!(matches!(e, MeshError::Format { .. }), "{e}");
        assert!(e.to_string().contains("x.stl") && e.to_string().contains(".stl"), "{e}");
        let e = load_mesh(Path::new("/nonexistent/x.OBJ")).unwrap_err();
        assert!(matches!(e, MeshError::Io { .. }), "{e}");
        assert!(e.to_string().starts_with("/nonexistent/x.OBJ"), "{e}");
    }

    #[test]
    fn cube_files_written_as_obj_ascii_and_binary_ply_load_equal() {
        use crate::mesh::test_fixtures::*;
        let dir = tempfile::tempdir().unwrap();
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.path().join(name);
            std::fs::write(&p, bytes).unwrap();
            p
        };
        let obj = load_mesh(&write("cube.obj", cube_obj().as_bytes())).unwrap();
        let ascii = load_mesh(&write("cube.PLY", cube_ply_ascii().as_bytes())).unwrap();
        let binary = load_mesh(&write("cube_bin.ply", &cube_ply_binary_le())).unwrap();
        assert_eq!(obj.mesh, cube_reference());
        assert_eq!(ascii.mesh, obj.mesh);
        assert_eq!(binary.mesh, obj.mesh);
        assert!(binary.file.ends_with("cube_bin.ply"));
        // A syntax fault in a file on disk names that file.
        let bad = write("bad.obj", b"v 0 0 0\nv 1 0\n");
        let e = load_mesh(&bad).unwrap_err();
        assert!(e.to_string().starts_with(&format!("{}:2: ", bad.display())), "{e}");
    }

    #[test]
    fn the_glmark2_bunny_loads_if_installed() {
        let path = Path::new("/usr/share/glmark2/models/bunny.obj");
        if !path.exists() {
            return; // Optional: Debian's glmark2-data.
        }
        let loaded = load_mesh(path).unwrap();
        assert!(loaded.mesh.triangles.len() > 1000);
        assert!(crate::mesh::validate(&loaded.mesh, &Default::default()).is_ok());
    }
}
