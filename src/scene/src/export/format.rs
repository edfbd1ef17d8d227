//! `scene.json`, field by field (docs/scene-export.md explains each). Everything a
//! renderer needs is here or in a file named here with its sha256; prose fields state
//! conventions so the JSON is readable without this source.

use crate::world::{BoundingSphere, Intrinsics, LightPaths, ScreenPlane};
use serde::{Deserialize, Serialize};

pub const SCENE_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneJson {
    pub format_version: u32,
    pub generator: String,
    pub units: Units,
    pub frames: Frames,
    pub probe: ProbeJson,
    pub materials: Vec<MaterialJson>,
    pub object: ObjectJson,
    pub screen: ScreenJson,
    pub projector: ProjectorJson,
    pub cameras: Vec<CameraJson>,
    pub mirror_sphere: Option<SphereJson>,
    /// The tracking board under the object (absent in exports made before it was).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub board: Option<BoardJson>,
    pub light_paths: LightPaths,
}

/// The tracking board as the twin renders it: a Lambertian rectangle in its own plane
/// (`z` its normal, the object on its `+z` side), placed in the board frame B.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardJson {
    /// `board_from_plane`, 4 × 4 rows.
    pub board_from_plane: [[f64; 4]; 4],
    pub half_width_m: f64,
    pub half_height_m: f64,
    pub material: String,
    /// What is printed on it (absent in older exports: a uniform plate).
    #[serde(default)]
    pub print: Option<BoardPrintJson>,
}

/// The board's print: a tag36h11 grid on white card, as `[world.board]` gives it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardPrintJson {
    pub tag_family: String,
    pub tag_rows: u32,
    pub tag_cols: u32,
    pub tag_size_m: f64,
    pub tag_gap_m: f64,
    pub first_tag_id: u32,
    /// The card's albedo (between the tags, and the margin) and the black cells'.
    pub paper_albedo: f64,
    pub ink_albedo: f64,
    pub layout: String,
}

/// A file beside scene.json: its path relative to the folder, and its bytes' hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRef {
    pub path: String,
    /// `sha256:<hex>` of the file's bytes.
    pub sha256: String,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Units {
    pub length: String,
    pub angle: String,
    pub radiance: String,
    pub pixel: String,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frames {
    pub world: String,
    pub board: String,
    pub camera: String,
    pub transforms: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeJson {
    pub file: FileRef,
    pub width_px: usize,
    pub height_px: usize,
    /// The lat-long convention in words (probe/convention.rs).
    pub convention: String,
    /// The same as formulas.
    pub direction_from_uv: String,
    pub uv_from_direction: String,
    /// `R_env`: d_probe = R_env d_board, rows of the 3 × 3 matrix.
    pub r_env_probe_from_board: [[f64; 3]; 3],
    pub r_env_formula: String,
    pub spin_rad: f64,
    /// `C`: the cameras' RGB (the export's radiance) per unit of the probe's RGB, rows;
    /// a renderer lights the object by `C Λ` for probe value `Λ`. Absent in older
    /// exports: the identity.
    #[serde(default = "identity3")]
    pub camera_from_probe: [[f64; 3]; 3],
}

fn identity3() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialJson {
    pub name: String,
    /// `vilcap-coupled-lambert-ggx-v1`, `lambertian` or `chrome-schlick` / `chrome-conductor`.
    pub model: String,
    /// Where the exact formula is written down.
    pub formula_reference: String,
    pub formula: String,
    /// Diffuse albedo (or reflectance) per channel.
    pub albedo: Option<[f64; 3]>,
    pub f0: Option<[f64; 3]>,
    pub alpha: Option<f64>,
    pub ior_n: Option<[f64; 3]>,
    pub ior_k: Option<[f64; 3]>,
    /// Screens: relative spread of the reflectance and its feature size.
    pub texture_amplitude: Option<f64>,
    pub texture_scale_m: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectJson {
    /// OBJ, positions in metres in the board frame B.
    pub mesh: FileRef,
    /// `Mesh::content_hash` of the mesh as exported (independent of file formatting).
    pub mesh_content_hash: String,
    pub source: String,
    pub material: String,
    pub bounds_board: BoundingSphere,
    pub poses: Vec<PoseJson>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseJson {
    pub index: usize,
    pub world_from_board: [[f64; 4]; 4],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScreenJson {
    pub shape: String,
    pub material: String,
    pub planes: Vec<ScreenPlane>,
    /// How a radiance image lies on its plane.
    pub image_mapping: String,
    /// Light spreading within the screen (1-σ), used when `light_paths.screen_spreading`.
    pub spreading_width_m: f64,
    pub radiance_frames: Vec<RadianceFrameJson>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadianceFrameJson {
    pub frame: u32,
    pub plane: usize,
    pub width_px: usize,
    pub height_px: usize,
    pub file: FileRef,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectorJson {
    pub width_px: u32,
    pub height_px: u32,
    pub intrinsics: Intrinsics,
    pub world_from_projector: [[f64; 4]; 4],
    pub black_level_fraction: f64,
    pub flare_fraction: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraJson {
    pub name: String,
    pub width_px: u32,
    pub height_px: u32,
    pub intrinsics: Intrinsics,
    pub distortion_model: String,
    /// `[k1, k2, p1, p2, k3]`.
    pub distortion: [f64; 5],
    pub vignetting_corner_fraction: f64,
    pub psf_sigma_px: f64,
    pub world_from_camera: [[f64; 4]; 4],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereJson {
    /// In the board frame B: it moves with the object's poses.
    pub centre_board_m: [f64; 3],
    pub radius_m: f64,
    pub material: String,
}
