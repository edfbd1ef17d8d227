//! Writing the export folder: files first (each through a temporary name), scene.json
//! last, so a folder with a scene.json is a whole export.

use super::error::ExportError;
use super::exr_rgb::{write_atomic, write_rgb_exr};
use super::format::*;
use super::matrices::{rows3, rows4};
use crate::hash::ContentHash;
use crate::mesh::{save_mesh, MeshFormat};
use crate::probe::{write_probe_exr, EnvRotation, ExrPrecision, LatLongProbe};
use crate::rig::RigFile;
use crate::world::{rotation_from_forward_up, SphereMaterial, World};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use std::path::Path;

/// The screen's radiance on one plane for one frame: linear camera RGB, row 0 at the
/// plane's +y edge, column 0 at its −x edge (format.rs `image_mapping`).
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenFrame {
    pub frame: u32,
    pub plane: usize,
    pub width_px: usize,
    pub height_px: usize,
    pub rgb: Vec<[f32; 3]>,
}

/// What an export is made of.
pub struct SceneInput<'a> {
    pub world: &'a World,
    pub rig: &'a RigFile,
    pub probe: &'a LatLongProbe,
    pub env: EnvRotation,
    /// One per pose, in capture order; at least one.
    pub world_from_board: &'a [Isometry3<f64>],
    pub screen_frames: &'a [ScreenFrame],
}

const BOARD_LAYOUT: &str = "in the plate's (x, y): the grid of tag_rows x tag_cols tags (tag_size_m the black square's side, tag_gap_m between black squares) centred on the origin, tags facing +z, ids row by row from first_tag_id, row 0 at the +y edge, each tag's cell (0, 0) at its top-left seen from +z with +y up; cells black where the tag36h11 bitmap is black (ink_albedo), white elsewhere and beyond the grid (paper_albedo)";

const CONVENTION: &str = "Probe frame P: right-handed, +z up (zenith). theta = angle from +z (0 at the zenith), \
phi = atan2(y, x) from +x toward +y. u = (phi + pi) / (2 pi) in [0, 1): u = 0 looks along -x, u = 0.25 along -y, \
u = 0.5 along +x (the image centre), u = 0.75 along +y. v = theta / pi: v = 0 is the zenith and the image's top \
row (EXR row 0), v = 1 the nadir. Texel (row, col) of a W x H image covers u in [col/W, (col+1)/W), \
v in [row/H, (row+1)/H). Blender's equirectangular world is this image flipped left-right.";
const DIRECTION_FROM_UV: &str = "theta = pi v, phi = 2 pi u - pi, d = (sin theta cos phi, sin theta sin phi, cos theta)";
const UV_FROM_DIRECTION: &str = "u = (atan2(d_y, d_x) + pi) / (2 pi) (u = 1 taken as 0), v = atan2(sqrt(d_x^2 + d_y^2), d_z) / pi";
const R_ENV: &str = "d_P = R_env d_B, R_env = R_z(-spin_rad) align; a direction d_B in the board frame looks up the probe at uv_from_direction(R_env d_B)";
const GGX_FORMULA: &str = "f = f_d + f_s (0 unless n.wi > 0 and n.wo > 0); f_s = D(h) G2(wi, wo) F(wo.h) / (4 (n.wi) (n.wo)); \
D = alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2); G2 = 1 / (1 + Lambda(wi) + Lambda(wo)), Lambda = (sqrt(1 + alpha^2 tan^2 theta) - 1) / 2; \
F = F0 + (1 - F0)(1 - c)^5; f_d = (albedo / pi) (1 - E(n.wi)) (1 - E(n.wo)) / (1 - E_avg), E(mu) the directional albedo of f_s alone, \
E_avg = 2 int_0^1 E(mu) mu dmu. The cosine of the rendering integral is not included.";

fn hashed(rel: &str, bytes: &[u8]) -> FileRef {
    FileRef { path: rel.to_string(), sha256: ContentHash::of(bytes).0 }
}

fn read(path: &Path) -> Result<Vec<u8>, ExportError> {
    std::fs::read(path).map_err(|e| ExportError::Io { path: path.display().to_string(), reason: e.to_string() })
}

/// Write the export into `dir` (created if missing) and return what scene.json holds.
pub fn export_scene(dir: &Path, input: &SceneInput) -> Result<SceneJson, ExportError> {
    let w = input.world;
    let spec = &w.spec;
    if input.world_from_board.is_empty() {
        return Err(ExportError::Invalid("no poses: give at least one world_from_board".into()));
    }
    let planes = spec.screen.planes();
    for f in input.screen_frames {
        if f.plane >= planes.len() {
            return Err(ExportError::Invalid(format!("frame {} names plane {}; the screen has {}", f.frame, f.plane, planes.len())));
        }
    }
    let io = |p: &Path, e: std::io::Error| ExportError::Io { path: p.display().to_string(), reason: e.to_string() };
    std::fs::create_dir_all(dir.join("screen")).map_err(|e| io(dir, e))?;

    let mesh_bytes = save_mesh(&dir.join("object.obj"), &w.object_mesh, MeshFormat::Obj, "vilcap scene export: the object in the board frame B, metres")?;
    write_probe_exr(&dir.join("probe.exr"), input.probe, ExrPrecision::F32)?;
    let probe_bytes = read(&dir.join("probe.exr"))?;
    let mut radiance_frames = Vec::new();
    for f in input.screen_frames {
        let rel = format!("screen/frame{:05}_plane{}.exr", f.frame, f.plane);
        let bytes = write_rgb_exr(&dir.join(&rel), f.width_px, f.height_px, &f.rgb)?;
        radiance_frames.push(RadianceFrameJson { frame: f.frame, plane: f.plane, width_px: f.width_px, height_px: f.height_px, file: hashed(&rel, &bytes) });
    }

    let o = &spec.object;
    let mut materials = vec![
        MaterialJson {
            name: "object".into(),
            model: "vilcap-coupled-lambert-ggx-v1".into(),
            formula_reference: "vilcap src/scene/src/material/brdf.rs and ggx.rs; docs/scene-export.md".into(),
            formula: GGX_FORMULA.into(),
            albedo: Some(o.albedo_fraction),
            f0: Some(o.f0_fraction),
            alpha: Some(o.ggx_alpha_rel),
            ior_n: None,
            ior_k: None,
            texture_amplitude: None,
            texture_scale_m: None,
        },
        MaterialJson {
            name: "screen".into(),
            model: "lambertian".into(),
            formula_reference: "docs/scene-export.md".into(),
            formula: "f = albedo / pi".into(),
            albedo: Some(spec.screen.reflectance_fraction),
            f0: None,
            alpha: None,
            ior_n: None,
            ior_k: None,
            texture_amplitude: Some(spec.screen.texture_amplitude_fraction),
            texture_scale_m: Some(spec.screen.texture_scale_m),
        },
    ];
    // The board: a Lambertian plate, its print below (the material's albedo is the card's).
    let [board_half_width_m, board_half_height_m] = spec.board.half_extents_m();
    materials.push(MaterialJson {
        name: "board".into(),
        model: "lambertian".into(),
        formula_reference: "docs/scene-export.md".into(),
        formula: "f = albedo / pi".into(),
        albedo: Some([spec.board.paper_fraction; 3]),
        f0: None,
        alpha: None,
        ior_n: None,
        ior_k: None,
        texture_amplitude: None,
        texture_scale_m: None,
    });
    let board = Some(BoardJson {
        board_from_plane: rows4(&spec.board.board_from_grid()),
        half_width_m: board_half_width_m,
        half_height_m: board_half_height_m,
        material: "board".into(),
        print: Some(BoardPrintJson {
            tag_family: spec.board.tag_family.clone(),
            tag_rows: spec.board.tag_rows,
            tag_cols: spec.board.tag_cols,
            tag_size_m: spec.board.tag_size_m,
            tag_gap_m: spec.board.tag_gap_m,
            first_tag_id: spec.board.first_tag_id,
            paper_albedo: spec.board.paper_fraction,
            ink_albedo: spec.board.ink_fraction,
            layout: BOARD_LAYOUT.into(),
        }),
    });
    let mirror_sphere = spec.sphere.as_ref().map(|s| {
        let (model, formula, f0, n, k) = match s.reflectance() {
            Some(SphereMaterial::ChromeConductor { n, k }) => {
                ("chrome-conductor", "perfect mirror; reflectance = unpolarised conductor Fresnel with complex index n + i k", None, Some(n), Some(k))
            }
            Some(SphereMaterial::ChromeSchlick { f0 }) => ("chrome-schlick", "perfect mirror; reflectance = F0 + (1 - F0)(1 - cos)^5", Some(f0), None, None),
            None => ("chrome-schlick", "perfect mirror", None, None, None),
        };
        materials.push(MaterialJson {
            name: "sphere".into(),
            model: model.into(),
            formula_reference: "docs/scene-export.md".into(),
            formula: formula.into(),
            albedo: None,
            f0,
            alpha: None,
            ior_n: n,
            ior_k: k,
            texture_amplitude: None,
            texture_scale_m: None,
        });
        SphereJson { centre_board_m: s.centre_board_m, radius_m: s.radius_m, material: "sphere".into() }
    });

    let mut cameras = Vec::new();
    for cam in &input.rig.cameras {
        let Some(optics) = spec.cameras.get(&cam.name) else {
            return Err(ExportError::Invalid(format!("camera `{}` has no optics in [world.cameras]", cam.name)));
        };
        let Some(r) = rotation_from_forward_up(cam.forward, optics.up) else {
            return Err(ExportError::Invalid(format!("camera `{}`: forward is parallel to up", cam.name)));
        };
        let [x, y, z] = cam.position_m;
        let pose = Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_rotation_matrix(&r));
        cameras.push(CameraJson {
            name: cam.name.clone(),
            width_px: cam.width_px,
            height_px: cam.height_px,
            intrinsics: optics.intrinsics(cam.width_px, cam.height_px),
            distortion_model: "opencv-brown-conrady [k1, k2, p1, p2, k3] on normalised coordinates".into(),
            distortion: optics.distortion(),
            vignetting_corner_fraction: optics.vignetting_corner_fraction,
            psf_sigma_px: optics.psf_sigma_px,
            world_from_camera: rows4(&pose),
        });
    }
    let pr = &input.rig.projector;
    let p = &spec.projector;
    let (Some(k), Some(pose)) = (p.intrinsics(pr.width_px, pr.height_px), p.world_from_projector()) else {
        return Err(ExportError::Invalid("the projector's intrinsics or pose are missing".into()));
    };

    let scene = SceneJson {
        format_version: SCENE_FORMAT_VERSION,
        generator: format!("vilcap-scene {}", env!("CARGO_PKG_VERSION")),
        units: Units {
            length: "m".into(),
            angle: "rad".into(),
            radiance: "linear camera RGB, relative (one unit = the screen radiance a probe value of 1 stands for)".into(),
            pixel: "px; pixel (i, j) covers [i, i+1) x [j, j+1), centres at +0.5; x right, y down".into(),
        },
        frames: Frames {
            world: "W, the rig frame: fixed to the room; screen, projector and cameras are fixed in it; +z up".into(),
            board: "B, the board frame: fixed to the object, its board and the mirrored sphere; turned by the pan/tilt".into(),
            camera: "OpenCV: x right, y down, z forward (the optical axis); the projector likewise".into(),
            transforms: "a_from_b is a 4x4 row-major matrix acting on column vectors: p_a = M p_b, translation in the last column".into(),
        },
        probe: ProbeJson {
            file: hashed("probe.exr", &probe_bytes),
            width_px: input.probe.width(),
            height_px: input.probe.height(),
            convention: CONVENTION.into(),
            direction_from_uv: DIRECTION_FROM_UV.into(),
            uv_from_direction: UV_FROM_DIRECTION.into(),
            r_env_probe_from_board: rows3(&input.env.probe_from_board()),
            r_env_formula: R_ENV.into(),
            spin_rad: input.env.spin_rad(),
            camera_from_probe: input.world.spec.camera_from_probe_rel,
        },
        materials,
        object: ObjectJson {
            mesh: hashed("object.obj", &mesh_bytes),
            mesh_content_hash: w.object_mesh.content_hash().0,
            source: w.object_source.clone(),
            material: "object".into(),
            bounds_board: w.object_bounds,
            poses: input.world_from_board.iter().enumerate().map(|(index, m)| PoseJson { index, world_from_board: rows4(m) }).collect(),
        },
        screen: ScreenJson {
            shape: spec.screen.shape.clone(),
            material: "screen".into(),
            planes,
            image_mapping: "image row 0 at the plane's +y_axis edge, column 0 at its -x_axis edge; pixel (col, row) centre at \
centre_m + ((col + 0.5)/W - 0.5) width_m x_axis + (0.5 - (row + 0.5)/H) height_m y_axis; radiance leaves along +normal"
                .into(),
            spreading_width_m: spec.screen.spreading_width_m,
            radiance_frames,
        },
        projector: ProjectorJson {
            width_px: pr.width_px,
            height_px: pr.height_px,
            intrinsics: k,
            world_from_projector: rows4(&pose),
            black_level_fraction: p.black_level_fraction,
            flare_fraction: p.flare_fraction,
        },
        cameras,
        mirror_sphere,
        board,
        light_paths: spec.light_paths,
    };
    let json_path = dir.join("scene.json");
    let text = serde_json::to_string_pretty(&scene)
        .map_err(|e| ExportError::Json { path: json_path.display().to_string(), reason: e.to_string() })?;
    write_atomic(&json_path, text.as_bytes())?;
    Ok(scene)
}

/// Read an export's scene.json back.
pub fn read_scene_json(path: &Path) -> Result<SceneJson, ExportError> {
    let text = read(path)?;
    serde_json::from_slice(&text).map_err(|e| ExportError::Json { path: path.display().to_string(), reason: e.to_string() })
}
