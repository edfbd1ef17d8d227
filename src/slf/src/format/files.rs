//! The SLF folder: `slf.json` (the description) and the EXR atlases it names by path
//! and sha256. Atlases are named after their content (`<role>-<first 16 hex>.exr`), so
//! one that did not change between snapshots (the geometry) is not written again, and
//! a new snapshot never overwrites a file an older description names. Each file is
//! written to a temporary name and renamed; the description last. A reader therefore
//! sees either the old snapshot or the new one, never a mix: if an atlas it was about to
//! read is gone (the writer cleans up after itself), it reads the newer description.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::atlas::{decode, encode, Atlas, Kind, Samples};
use super::error::FormatError;
use super::quality::{DirectionalPsiH, VertexQuality};
use super::snapshot::{ModelSnapshot, PartSnapshot, SlfSnapshot, SnapshotGeometry, SvdSnapshot, WlsCellsSnapshot, WlsSnapshot};
use crate::wls::Basis;

pub const DESCRIPTION_FILE: &str = "slf.json";
pub const FORMAT_NAME: &str = "vilcap-slf";
/// The version this build writes. It reads every version from 1 up to it: version 2
/// added the optional `quality` atlas (a version-1 description never names one),
/// version 3 the `wls-cells` part (a quadtree field's cells).
pub const FORMAT_VERSION: u32 = 3;
/// The oldest version this build reads.
pub const OLDEST_FORMAT_VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AtlasRef {
    path: String,
    sha256: String,
    elements: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "representation", rename_all = "lowercase")]
enum PartDescription {
    Wls { camera_position: String, basis: String, support: f64, centres: Vec<[f64; 2]>, coefficients: AtlasRef },
    Svd { camera_position: String, rank: usize, view_map_size: usize, vertices: AtlasRef, patches: AtlasRef, view_maps: AtlasRef },
    /// Version 3: a quadtree field, centres and supports of its own per vertex.
    #[serde(rename = "wls-cells")]
    WlsCells { camera_position: String, basis: String, vertices: AtlasRef, cells: AtlasRef },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Description {
    format: String,
    format_version: u32,
    sequence: u64,
    images: u64,
    vertex_count: usize,
    triangle_count: usize,
    vertices: AtlasRef,
    triangles: AtlasRef,
    parts: Vec<PartDescription>,
    /// Version 2: ψ per vertex (`quality.rs`); absent where the writer tracks none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    quality: Option<AtlasRef>,
    /// Version 3, with `quality`: its directions (local frame), and ψ_h per vertex and
    /// direction (`quality.rs`, `DirectionalPsiH`). Both or neither.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    quality_directions: Option<AtlasRef>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    quality_psi_h: Option<AtlasRef>,
}

fn sha256(bytes: &[u8]) -> String {
    format!("sha256:{}", hex::encode(Sha256::digest(bytes)))
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> FormatError + '_ {
    move |source| FormatError::Io { path: path.to_path_buf(), source }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}

/// Writes atlases, collecting their names.
struct Writer<'a> {
    dir: &'a Path,
    written: BTreeSet<String>,
}

impl Writer<'_> {
    fn atlas(&mut self, role: &str, atlas: &Atlas) -> Result<AtlasRef, FormatError> {
        let bytes = encode(atlas).map_err(FormatError::Inconsistent)?;
        let sha = sha256(&bytes);
        let hex = sha.trim_start_matches("sha256:");
        let name = format!("{role}-{}.exr", &hex[..16]);
        let path = self.dir.join(&name);
        if !path.exists() {
            write_atomic(&path, &bytes)?;
        }
        self.written.insert(name.clone());
        Ok(AtlasRef { path: name, sha256: sha, elements: atlas.elements })
    }
}

fn f32s(v: impl IntoIterator<Item = f32>) -> Samples {
    Samples::F32(v.into_iter().collect())
}

fn xyz_channels(prefix: &str, v: &[[f32; 3]]) -> Vec<(String, Samples)> {
    ["X", "Y", "Z"].iter().enumerate().map(|(k, axis)| (format!("{prefix}.{axis}"), f32s(v.iter().map(|p| p[k])))).collect()
}

const RGB: [&str; 3] = ["R", "G", "B"];

fn wls_channel_names(terms: usize) -> Vec<String> {
    let mut out: Vec<String> = (0..terms).flat_map(|t| RGB.iter().map(move |c| format!("t{t}.{c}"))).collect();
    out.push("weight".into());
    out
}

/// A `wls-cells` part's cell atlas: the centre, the support, then the terms.
fn cell_channel_names(terms: usize) -> Vec<String> {
    let mut out: Vec<String> = vec!["C.X".into(), "C.Y".into(), "support".into()];
    out.extend((0..terms).flat_map(|t| RGB.iter().map(move |c| format!("t{t}.{c}"))));
    out
}

fn parse_basis(name: &str) -> Option<Basis> {
    match name {
        "linear" => Some(Basis::Linear),
        "quadratic" => Some(Basis::Quadratic),
        _ => None,
    }
}

fn svd_vertex_channel_names(rank: usize) -> Vec<String> {
    let mut out: Vec<String> = (0..rank).flat_map(|j| RGB.iter().map(move |c| format!("u{j}.{c}"))).collect();
    out.push("patch".into());
    out
}

fn basis_name(b: Basis) -> &'static str {
    match b {
        Basis::Linear => "linear",
        Basis::Quadratic => "quadratic",
    }
}

/// Write `snapshot` into `dir` (created if missing) and remove the atlases no longer
/// named. Returns the description's path. No quality atlas: see
/// [`write_snapshot_with_quality`].
pub fn write_snapshot(dir: &Path, snapshot: &SlfSnapshot) -> Result<PathBuf, FormatError> {
    write_snapshot_with_quality(dir, snapshot, None)
}

/// The channels of the quality atlas, in the order [`VertexQuality`] holds them.
const QUALITY_CHANNELS: [&str; 3] = ["psi", "psi_p", "psi_h"];

/// [`write_snapshot`], with ψ per vertex when `quality` is given (checked first:
/// one value per vertex, each in its range or NaN, ψ its parts').
pub fn write_snapshot_with_quality(dir: &Path, snapshot: &SlfSnapshot, quality: Option<&VertexQuality>) -> Result<PathBuf, FormatError> {
    let n = snapshot.vertex_count();
    let g = &snapshot.geometry;
    if g.normals.len() != n {
        return Err(FormatError::Inconsistent(format!("{n} positions but {} normals", g.normals.len())));
    }
    if let Some(q) = quality {
        q.check(n).map_err(|reason| FormatError::Inconsistent(format!("quality: {reason}")))?;
    }
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut w = Writer { dir, written: BTreeSet::new() };
    let mut vertex_channels = xyz_channels("P", &g.positions_m);
    vertex_channels.extend(xyz_channels("N", &g.normals));
    let vertices = w.atlas("vertices", &Atlas { elements: n, channels: vertex_channels })?;
    let tri = |k: usize| Samples::U32(g.triangles.iter().map(|t| t[k]).collect());
    let triangles = w.atlas("triangles", &Atlas { elements: g.triangles.len(), channels: vec![("A".into(), tri(0)), ("B".into(), tri(1)), ("C".into(), tri(2))] })?;
    let mut parts = Vec::new();
    for (index, part) in snapshot.parts.iter().enumerate() {
        let camera_position = part.camera_position.clone();
        parts.push(match &part.model {
            ModelSnapshot::Wls(m) => {
                let terms = m.basis.len();
                let elements = n * m.centres.len();
                if m.coefficients.len() != elements * 3 * terms || m.weights.len() != elements {
                    return Err(FormatError::Inconsistent(format!("part {index}: WLS arrays do not match {n} vertices × {} centres", m.centres.len())));
                }
                let mut channels: Vec<(String, Samples)> = Vec::new();
                for (k, name) in wls_channel_names(terms).into_iter().enumerate().take(3 * terms) {
                    let (t, ch) = (k / 3, k % 3);
                    channels.push((name, f32s((0..elements).map(|e| m.coefficients[(e * 3 + ch) * terms + t]))));
                }
                channels.push(("weight".into(), f32s(m.weights.iter().copied())));
                let coefficients = w.atlas(&format!("part{index}-wls"), &Atlas { elements, channels })?;
                PartDescription::Wls { camera_position, basis: basis_name(m.basis).into(), support: m.support, centres: m.centres.clone(), coefficients }
            }
            ModelSnapshot::WlsCells(m) => {
                let terms = m.basis.len();
                let cells = m.centres.len();
                if m.first_cell.len() != n || m.cell_count.len() != n || m.supports.len() != cells || m.coefficients.len() != cells * 3 * terms {
                    return Err(FormatError::Inconsistent(format!("part {index}: WLS cell arrays do not match {n} vertices and {cells} cells")));
                }
                if let Some(v) = (0..n).find(|&v| m.first_cell[v] as usize + m.cell_count[v] as usize > cells) {
                    return Err(FormatError::Inconsistent(format!("part {index}: vertex {v}'s cells run past the {cells} cells")));
                }
                let vertex_channels = vec![("first".into(), Samples::U32(m.first_cell.clone())), ("count".into(), Samples::U32(m.cell_count.clone()))];
                let vertices = w.atlas(&format!("part{index}-wls-vertices"), &Atlas { elements: n, channels: vertex_channels })?;
                let mut channels: Vec<(String, Samples)> = vec![
                    ("C.X".into(), f32s(m.centres.iter().map(|c| c[0]))),
                    ("C.Y".into(), f32s(m.centres.iter().map(|c| c[1]))),
                    ("support".into(), f32s(m.supports.iter().copied())),
                ];
                for (k, name) in cell_channel_names(terms).into_iter().skip(3).enumerate() {
                    let (t, ch) = (k / 3, k % 3);
                    channels.push((name, f32s((0..cells).map(|e| m.coefficients[(e * 3 + ch) * terms + t]))));
                }
                let cells = w.atlas(&format!("part{index}-wls-cells"), &Atlas { elements: cells, channels })?;
                PartDescription::WlsCells { camera_position, basis: basis_name(m.basis).into(), vertices, cells }
            }
            ModelSnapshot::Svd(m) => {
                let r = m.rank;
                let patches = m.patch_centroids_m.len();
                let map_texels = m.view_map_size * m.view_map_size;
                if m.u.len() != n * 3 * r || m.patch_of.len() != n || m.patch_normals.len() != patches || m.patch_has_map.len() != patches || m.view_maps.len() != patches * map_texels * r {
                    return Err(FormatError::Inconsistent(format!("part {index}: SVD arrays do not match {n} vertices, {patches} patches, rank {r}")));
                }
                let mut channels: Vec<(String, Samples)> = Vec::new();
                for (k, name) in svd_vertex_channel_names(r).into_iter().enumerate().take(3 * r) {
                    let (j, ch) = (k / 3, k % 3);
                    channels.push((name, f32s((0..n).map(|v| m.u[(v * 3 + ch) * r + j]))));
                }
                channels.push(("patch".into(), Samples::U32(m.patch_of.clone())));
                let vertices = w.atlas(&format!("part{index}-svd-vertices"), &Atlas { elements: n, channels })?;
                let mut patch_channels = xyz_channels("C", &m.patch_centroids_m);
                patch_channels.extend(xyz_channels("N", &m.patch_normals));
                patch_channels.push(("has_map".into(), Samples::U32(m.patch_has_map.iter().map(|b| *b as u32).collect())));
                let patches_ref = w.atlas(&format!("part{index}-svd-patches"), &Atlas { elements: patches, channels: patch_channels })?;
                let maps = (0..r).map(|j| (format!("c{j}"), f32s((0..patches * map_texels).map(|e| m.view_maps[e * r + j])))).collect();
                let view_maps = w.atlas(&format!("part{index}-svd-viewmaps"), &Atlas { elements: patches * map_texels, channels: maps })?;
                PartDescription::Svd { camera_position, rank: r, view_map_size: m.view_map_size, vertices, patches: patches_ref, view_maps }
            }
        });
    }
    let (mut quality_directions, mut quality_psi_h) = (None, None);
    let quality = match quality {
        Some(q) => {
            let channels = QUALITY_CHANNELS.iter().zip([&q.psi, &q.psi_p, &q.psi_h]).map(|(name, v)| (name.to_string(), Samples::F32(v.clone()))).collect();
            if let Some(d) = &q.directional {
                let k = d.directions.len();
                quality_directions = Some(w.atlas("quality_directions", &Atlas { elements: k, channels: xyz_channels("D", &d.directions) })?);
                quality_psi_h = Some(w.atlas("quality_psi_h", &Atlas { elements: n * k, channels: vec![("psi_h".into(), Samples::F32(d.psi_h.clone()))] })?);
            }
            Some(w.atlas("quality", &Atlas { elements: n, channels })?)
        }
        None => None,
    };
    let description = Description {
        format: FORMAT_NAME.into(),
        format_version: FORMAT_VERSION,
        sequence: snapshot.sequence,
        images: snapshot.images,
        vertex_count: n,
        triangle_count: g.triangles.len(),
        vertices,
        triangles,
        parts,
        quality,
        quality_directions,
        quality_psi_h,
    };
    let json = serde_json::to_vec_pretty(&description).map_err(|e| FormatError::Inconsistent(e.to_string()))?;
    let path = dir.join(DESCRIPTION_FILE);
    write_atomic(&path, &json)?;
    // Only now may the previous snapshot's atlases go.
    for entry in std::fs::read_dir(dir).map_err(io(dir))?.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if name.ends_with(".exr") && !w.written.contains(&name) && is_atlas_name(&name) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
    Ok(path)
}

/// Only files this writer names (so nothing else in the folder is ever removed).
fn is_atlas_name(name: &str) -> bool {
    let stem = name.trim_end_matches(".exr");
    let Some((role, hash)) = stem.rsplit_once('-') else { return false };
    hash.len() == 16 && hash.chars().all(|c| c.is_ascii_hexdigit()) && (role == "vertices" || role == "triangles" || matches!(role, "quality" | "quality_directions" | "quality_psi_h") || role.starts_with("part"))
}

/// Read the snapshot in `dir`, checking every atlas against its hash (the quality
/// atlas too, if it names one; see [`read_snapshot_with_quality`]).
pub fn read_snapshot(dir: &Path) -> Result<SlfSnapshot, FormatError> {
    read_snapshot_with_quality(dir).map(|(snapshot, _)| snapshot)
}

/// The snapshot in `dir` and its ψ per vertex (`None`: the file holds none — a
/// version-1 file, or a writer that tracks no quality).
pub fn read_snapshot_with_quality(dir: &Path) -> Result<(SlfSnapshot, Option<VertexQuality>), FormatError> {
    // An atlas removed under us by a newer write: that newer description is complete.
    match read_once(dir) {
        Err(FormatError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound && dir.join(DESCRIPTION_FILE).exists() => read_once(dir),
        other => other,
    }
}

fn read_once(dir: &Path) -> Result<(SlfSnapshot, Option<VertexQuality>), FormatError> {
    let path = dir.join(DESCRIPTION_FILE);
    let text = std::fs::read(&path).map_err(io(&path))?;
    let value: serde_json::Value = serde_json::from_slice(&text).map_err(|e| FormatError::NotSlf { path: path.clone(), reason: e.to_string() })?;
    if value.get("format").and_then(|f| f.as_str()) != Some(FORMAT_NAME) {
        return Err(FormatError::NotSlf { path, reason: format!("field `format` must be \"{FORMAT_NAME}\"") });
    }
    let found = value.get("format_version").and_then(|v| v.as_u64()).unwrap_or(0) as u32;
    if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&found) {
        return Err(FormatError::Version { path, found, oldest: OLDEST_FORMAT_VERSION, newest: FORMAT_VERSION });
    }
    let d: Description = serde_json::from_value(value).map_err(|e| FormatError::NotSlf { path: path.clone(), reason: e.to_string() })?;
    let load = |r: &AtlasRef, want: &[(String, Kind)], expected: usize, field: &str| -> Result<Atlas, FormatError> {
        if r.elements != expected {
            return Err(FormatError::Field { path: path.clone(), field: format!("{field}.elements"), reason: format!("{} elements; the description's sizes need {expected}", r.elements) });
        }
        if !is_atlas_name(&r.path) {
            return Err(FormatError::Field { path: path.clone(), field: format!("{field}.path"), reason: format!("`{}` is not an atlas name this format writes", r.path) });
        }
        let file = dir.join(&r.path);
        let bytes = std::fs::read(&file).map_err(io(&file))?;
        let actual = sha256(&bytes);
        if actual != r.sha256 {
            return Err(FormatError::Hash { path: file, field: field.to_string(), named: r.sha256.clone(), actual });
        }
        decode(&bytes, r.elements, want).map_err(|reason| FormatError::Atlas { path: file, field: field.to_string(), reason })
    };
    let f = |names: &[String]| names.iter().map(|n| (n.clone(), Kind::F32)).collect::<Vec<_>>();
    let xyz = |p: &str| ["X", "Y", "Z"].map(|a| format!("{p}.{a}")).to_vec();
    let n = d.vertex_count;
    let verts = load(&d.vertices, &f(&[xyz("P"), xyz("N")].concat()), n, "vertices")?;
    let tris = load(&d.triangles, &["A", "B", "C"].map(|c| (c.to_string(), Kind::U32)), d.triangle_count, "triangles")?;
    let geometry = SnapshotGeometry { positions_m: triples(&verts, 0), normals: triples(&verts, 3), triangles: (0..d.triangle_count).map(|t| [0, 1, 2].map(|k| u32s(&tris, k)[t])).collect() };
    if let Some((t, v)) = geometry.triangles.iter().enumerate().find_map(|(t, tri)| tri.iter().find(|v| **v as usize >= n).map(|v| (t, *v))) {
        return Err(FormatError::Field { path: path.clone(), field: "triangles".into(), reason: format!("triangle {t} names vertex {v} of {n}") });
    }
    let mut parts = Vec::new();
    for (index, p) in d.parts.iter().enumerate() {
        let field = |name: &str| format!("parts[{index}].{name}");
        parts.push(match p {
            PartDescription::Wls { camera_position, basis, support, centres, coefficients } => {
                let Some(basis) = parse_basis(basis) else {
                    return Err(FormatError::Field { path: path.clone(), field: field("basis"), reason: format!("`{basis}`: expected linear or quadratic") });
                };
                if !(support.is_finite() && *support > 0.0) || centres.is_empty() {
                    return Err(FormatError::Field { path: path.clone(), field: field("support"), reason: "a positive support and at least one centre are needed".into() });
                }
                let terms = basis.len();
                let elements = n * centres.len();
                let atlas = load(coefficients, &f(&wls_channel_names(terms)), elements, &field("coefficients"))?;
                let mut c = vec![0.0f32; elements * 3 * terms];
                for k in 0..3 * terms {
                    let (t, ch) = (k / 3, k % 3);
                    for (e, v) in f32_channel(&atlas, k).iter().enumerate() {
                        c[(e * 3 + ch) * terms + t] = *v;
                    }
                }
                let weights = f32_channel(&atlas, 3 * terms).to_vec();
                PartSnapshot { camera_position: camera_position.clone(), model: ModelSnapshot::Wls(WlsSnapshot { basis, support: *support, centres: centres.clone(), coefficients: c, weights }) }
            }
            PartDescription::WlsCells { .. } if found < 3 => {
                return Err(FormatError::Field { path: path.clone(), field: field("representation"), reason: format!("a wls-cells part needs format_version 3 or later; this description says {found}") })
            }
            PartDescription::WlsCells { camera_position, basis, vertices, cells } => {
                let Some(basis) = parse_basis(basis) else {
                    return Err(FormatError::Field { path: path.clone(), field: field("basis"), reason: format!("`{basis}`: expected linear or quadratic") });
                };
                let terms = basis.len();
                let va = load(vertices, &[("first".to_string(), Kind::U32), ("count".to_string(), Kind::U32)], n, &field("vertices"))?;
                let (first_cell, cell_count) = (u32s(&va, 0).to_vec(), u32s(&va, 1).to_vec());
                let count = cells.elements;
                if let Some(v) = (0..n).find(|&v| first_cell[v] as usize + cell_count[v] as usize > count) {
                    return Err(FormatError::Field { path: path.clone(), field: field("vertices"), reason: format!("vertex {v}'s cells {} + {} run past the {count} cells", first_cell[v], cell_count[v]) });
                }
                let ca = load(cells, &f(&cell_channel_names(terms)), count, &field("cells"))?;
                let supports = f32_channel(&ca, 2).to_vec();
                if let Some(k) = supports.iter().position(|h| !(h.is_finite() && *h > 0.0)) {
                    return Err(FormatError::Atlas { path: dir.join(&cells.path), field: field("cells"), reason: format!("cell {k}'s support {} is not positive", supports[k]) });
                }
                let (cx, cy) = (f32_channel(&ca, 0), f32_channel(&ca, 1));
                let mut coefficients = vec![0.0f32; count * 3 * terms];
                for k in 0..3 * terms {
                    let (t, ch) = (k / 3, k % 3);
                    for (e, v) in f32_channel(&ca, 3 + k).iter().enumerate() {
                        coefficients[(e * 3 + ch) * terms + t] = *v;
                    }
                }
                PartSnapshot {
                    camera_position: camera_position.clone(),
                    model: ModelSnapshot::WlsCells(WlsCellsSnapshot { basis, first_cell, cell_count, centres: (0..count).map(|e| [cx[e], cy[e]]).collect(), supports, coefficients }),
                }
            }
            PartDescription::Svd { camera_position, rank, view_map_size, vertices, patches, view_maps } => {
                let r = *rank;
                if r == 0 || *view_map_size < 2 {
                    return Err(FormatError::Field { path: path.clone(), field: field("rank"), reason: "rank must be ≥ 1 and view_map_size ≥ 2".into() });
                }
                let names = svd_vertex_channel_names(r);
                let mut want = f(&names[..3 * r]);
                want.push(("patch".into(), Kind::U32));
                let va = load(vertices, &want, n, &field("vertices"))?;
                let mut u = vec![0.0f32; n * 3 * r];
                for k in 0..3 * r {
                    let (j, ch) = (k / 3, k % 3);
                    for (v, x) in f32_channel(&va, k).iter().enumerate() {
                        u[(v * 3 + ch) * r + j] = *x;
                    }
                }
                let patch_of = u32s(&va, 3 * r).to_vec();
                let count = patches.elements;
                let mut want = f(&[xyz("C"), xyz("N")].concat());
                want.push(("has_map".into(), Kind::U32));
                let pa = load(patches, &want, count, &field("patches"))?;
                if let Some(v) = patch_of.iter().position(|p| *p as usize >= count) {
                    return Err(FormatError::Field { path: path.clone(), field: field("vertices"), reason: format!("vertex {v} names patch {} of {count}", patch_of[v]) });
                }
                let texels = view_map_size * view_map_size;
                let ma = load(view_maps, &f(&(0..r).map(|j| format!("c{j}")).collect::<Vec<_>>()), count * texels, &field("view_maps"))?;
                let mut maps = vec![0.0f32; count * texels * r];
                for j in 0..r {
                    for (e, x) in f32_channel(&ma, j).iter().enumerate() {
                        maps[e * r + j] = *x;
                    }
                }
                PartSnapshot {
                    camera_position: camera_position.clone(),
                    model: ModelSnapshot::Svd(SvdSnapshot {
                        rank: r,
                        view_map_size: *view_map_size,
                        patch_of,
                        u,
                        patch_centroids_m: triples(&pa, 0),
                        patch_normals: triples(&pa, 3),
                        patch_has_map: u32s(&pa, 6).iter().map(|b| *b != 0).collect(),
                        view_maps: maps,
                    }),
                }
            }
        });
    }
    if d.quality.is_none() && (d.quality_directions.is_some() || d.quality_psi_h.is_some()) {
        return Err(FormatError::Field { path: path.clone(), field: "quality_directions".into(), reason: "directional ψ_h without the quality atlas".into() });
    }
    let quality = match &d.quality {
        None => None,
        Some(_) if found < 2 => return Err(FormatError::Field { path: path.clone(), field: "quality".into(), reason: format!("a quality atlas needs format_version 2 or later; this description says {found}") }),
        Some(r) => {
            let atlas = load(r, &QUALITY_CHANNELS.map(|c| (c.to_string(), Kind::F32)), n, "quality")?;
            let directional = match (&d.quality_directions, &d.quality_psi_h) {
                (None, None) => None,
                (Some(_), Some(_)) if found < 3 => {
                    return Err(FormatError::Field { path: path.clone(), field: "quality_directions".into(), reason: format!("directional ψ_h needs format_version 3 or later; this description says {found}") })
                }
                (Some(dr), Some(hr)) => {
                    let da = load(dr, &f(&xyz("D")), dr.elements, "quality_directions")?;
                    let ha = load(hr, &[("psi_h".to_string(), Kind::F32)], n * dr.elements, "quality_psi_h")?;
                    Some(DirectionalPsiH { directions: triples(&da, 0), psi_h: f32_channel(&ha, 0).to_vec() })
                }
                _ => return Err(FormatError::Field { path: path.clone(), field: "quality_directions".into(), reason: "quality_directions and quality_psi_h come together".into() }),
            };
            let q = VertexQuality { psi: f32_channel(&atlas, 0).to_vec(), psi_p: f32_channel(&atlas, 1).to_vec(), psi_h: f32_channel(&atlas, 2).to_vec(), directional };
            q.check(n).map_err(|reason| FormatError::Atlas { path: dir.join(&r.path), field: "quality".into(), reason })?;
            Some(q)
        }
    };
    Ok((SlfSnapshot { sequence: d.sequence, images: d.images, geometry, parts }, quality))
}

fn f32_channel(a: &Atlas, k: usize) -> &[f32] {
    match &a.channels[k].1 {
        Samples::F32(v) => v,
        Samples::U32(_) => unreachable!("decode checked the kinds"),
    }
}

fn u32s(a: &Atlas, k: usize) -> &[u32] {
    match &a.channels[k].1 {
        Samples::U32(v) => v,
        Samples::F32(_) => unreachable!("decode checked the kinds"),
    }
}

fn triples(a: &Atlas, first: usize) -> Vec<[f32; 3]> {
    let (x, y, z) = (f32_channel(a, first), f32_channel(a, first + 1), f32_channel(a, first + 2));
    (0..a.elements).map(|e| [x[e], y[e], z[e]]).collect()
}
