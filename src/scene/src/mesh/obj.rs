//! Wavefront OBJ: `v`, `vt`, `vn` and `f` (triangles, quads and n-gons fan-triangulated,
//! 1-based or negative indices). OBJ indexes each attribute separately; the mesh has
//! one index per corner, so corners with identical (v, vt, vn) are welded into one
//! vertex. Grouping and material lines are ignored, with a note.

use super::error::MeshError;
use super::geometry::{normalized, Mesh};
use super::load::LoadedMesh;
use std::collections::{BTreeMap, HashMap};

/// One face corner: 0-based indices, resolved from negatives, not yet range-checked.
#[derive(Clone, Copy)]
struct Corner {
    v: i64,
    vt: Option<i64>,
    vn: Option<i64>,
}

struct Face {
    line: usize,
    corners: Vec<Corner>,
}

pub fn parse_obj(text: &str, file: &str) -> Result<LoadedMesh, MeshError> {
    let syntax = |line: usize, reason: String| MeshError::Syntax { file: file.to_string(), line, reason };
    let (mut v, mut vt, mut vn) = (Vec::<[f64; 3]>::new(), Vec::<[f64; 2]>::new(), Vec::<[f64; 3]>::new());
    let mut faces = Vec::<Face>::new();
    let mut ignored: BTreeMap<String, (usize, usize)> = BTreeMap::new(); // keyword → (count, first line)

    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let content = raw.split('#').next().unwrap_or("");
        let mut tokens = content.split_whitespace();
        let Some(keyword) = tokens.next() else { continue };
        let args: Vec<&str> = tokens.collect();
        match keyword {
            "v" => v.push(floats::<3>(&args, 3, 0.0).map_err(|r| syntax(line, format!("`v`: {r}")))?),
            "vn" => vn.push(floats::<3>(&args, 3, 0.0).map_err(|r| syntax(line, format!("`vn`: {r}")))?),
            // `vt u [v [w]]`: v defaults to 0, w is dropped.
            "vt" => vt.push(floats::<2>(&args, 1, 0.0).map_err(|r| syntax(line, format!("`vt`: {r}")))?),
            "f" => {
                if args.len() < 3 {
                    return Err(syntax(line, format!("`f` needs at least 3 corners, found {}", args.len())));
                }
                let counts = (v.len(), vt.len(), vn.len());
                let corners = args
                    .iter()
                    .map(|a| corner(a, counts))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|r| syntax(line, format!("`f`: {r}")))?;
                faces.push(Face { line, corners });
            }
            other => {
                ignored.entry(other.to_string()).or_insert((0, line)).0 += 1;
            }
        }
    }

    // Range checks once everything is read: a face may name a vertex defined later.
    for f in &faces {
        for c in &f.corners {
            let check = |idx: i64, len: usize, what: &str| {
                if idx < 0 || idx as usize >= len {
                    Err(syntax(f.line, format!("`f`: {what} index {} is out of range (the file has {len})", idx + 1)))
                } else {
                    Ok(())
                }
            };
            check(c.v, v.len(), "vertex")?;
            if let Some(t) = c.vt {
                check(t, vt.len(), "texture")?;
            }
            if let Some(n) = c.vn {
                check(n, vn.len(), "normal")?;
            }
        }
    }

    let mut notes: Vec<String> =
        ignored.iter().map(|(k, (n, first))| format!("ignored {n} `{k}` line(s), first at line {first}")).collect();
    let all = |p: &dyn Fn(&Corner) -> bool| faces.iter().flat_map(|f| &f.corners).all(p);
    let any = |p: &dyn Fn(&Corner) -> bool| faces.iter().flat_map(|f| &f.corners).any(p);
    // An attribute on only some corners cannot be one-per-corner; drop it and say so,
    // so validation can refuse clearly if it was needed.
    let keep_uv = all(&|c| c.vt.is_some());
    let keep_n = all(&|c| c.vn.is_some());
    if !keep_uv && any(&|c| c.vt.is_some()) {
        notes.push("texture coordinates dropped: some face corners have none".into());
    }
    if !keep_n && any(&|c| c.vn.is_some()) {
        notes.push("normals dropped: some face corners have none".into());
    }

    let mesh = if !keep_uv && !keep_n {
        // Positions only: keep the file's vertex order and indices, so the mesh is the
        // file's (and equal to the same mesh saved as PLY); unused vertices stay for
        // repair to count.
        let triangles = fan(&faces, |c| c.v as u32);
        Mesh { positions_m: v, normals: None, uvs: None, triangles }
    } else {
        weld(&faces, &v, &vt, &vn, keep_uv, keep_n)
    };
    Ok(LoadedMesh { mesh, file: file.to_string(), notes })
}

fn fan(faces: &[Face], mut index: impl FnMut(&Corner) -> u32) -> Vec<[u32; 3]> {
    let mut out = Vec::with_capacity(faces.len() * 2);
    for f in faces {
        let ids: Vec<u32> = f.corners.iter().map(&mut index).collect();
        for k in 1..ids.len() - 1 {
            out.push([ids[0], ids[k], ids[k + 1]]);
        }
    }
    out
}

/// One vertex per distinct (v, vt, vn) in order of first use.
fn weld(faces: &[Face], v: &[[f64; 3]], vt: &[[f64; 2]], vn: &[[f64; 3]], keep_uv: bool, keep_n: bool) -> Mesh {
    let mut ids: HashMap<(i64, i64, i64), u32> = HashMap::new();
    let mut mesh = Mesh { normals: keep_n.then(Vec::new), uvs: keep_uv.then(Vec::new), ..Default::default() };
    let triangles = fan(faces, |c| {
        let key = (c.v, if keep_uv { c.vt.unwrap_or(-1) } else { -1 }, if keep_n { c.vn.unwrap_or(-1) } else { -1 });
        *ids.entry(key).or_insert_with(|| {
            mesh.positions_m.push(v[c.v as usize]);
            if let (Some(uvs), Some(t)) = (mesh.uvs.as_mut(), c.vt) {
                uvs.push(vt[t as usize]);
            }
            if let (Some(ns), Some(n)) = (mesh.normals.as_mut(), c.vn) {
                // Exporters write unnormalised normals; the mesh promises unit ones.
                ns.push(normalized(vn[n as usize]).unwrap_or(vn[n as usize]));
            }
            (mesh.positions_m.len() - 1) as u32
        })
    });
    mesh.triangles = triangles;
    mesh
}

/// `N` floats from `args`, at least `min` given, missing ones `default`; extra ones
/// (a `w`, or vertex colours after `v x y z`) are ignored.
fn floats<const N: usize>(args: &[&str], min: usize, default: f64) -> Result<[f64; N], String> {
    if args.len() < min {
        return Err(format!("expected at least {min} numbers, found {}", args.len()));
    }
    let mut out = [default; N];
    for (k, a) in args.iter().take(N).enumerate() {
        out[k] = a.parse::<f64>().map_err(|_| format!("`{a}` is not a number"))?;
    }
    Ok(out)
}

/// `v`, `v/vt`, `v//vn` or `v/vt/vn`; 1-based, or negative counting back from the
/// last element defined so far.
fn corner(token: &str, counts: (usize, usize, usize)) -> Result<Corner, String> {
    let mut parts = token.split('/');
    let resolve = |s: &str, count: usize, what: &str| -> Result<i64, String> {
        let i: i64 = s.parse().map_err(|_| format!("`{token}`: {what} index `{s}` is not an integer"))?;
        match i {
            0 => Err(format!("`{token}`: {what} index 0 (OBJ indices start at 1)")),
            i if i > 0 => Ok(i - 1),
            i => {
                let r = count as i64 + i;
                if r < 0 {
                    Err(format!("`{token}`: {what} index {i} reaches before the first (only {count} defined)"))
                } else {
                    Ok(r)
                }
            }
        }
    };
    let v = resolve(parts.next().unwrap_or(""), counts.0, "vertex")?;
    let vt = match parts.next() {
        None | Some("") => None,
        Some(s) => Some(resolve(s, counts.1, "texture")?),
    };
    let vn = match parts.next() {
        None | Some("") => None,
        Some(s) => Some(resolve(s, counts.2, "normal")?),
    };
    if parts.next().is_some() {
        return Err(format!("`{token}` has more than three `/`-separated indices"));
    }
    Ok(Corner { v, vt, vn })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_fixtures::{cube_obj, cube_reference};

    #[test]
    fn a_quad_cube_is_triangulated_into_twelve_outward_triangles() {
        let m = parse_obj(&cube_obj(), "cube.obj").unwrap();
        assert_eq!(m.mesh, cube_reference());
        assert_eq!(m.mesh.triangles.len(), 12);
        assert!(m.mesh.is_closed_manifold());
        assert!((m.mesh.signed_volume_m3() - 1.0).abs() < 1e-12);
        assert!(m.notes.iter().any(|n| n.contains("`o`")), "{:?}", m.notes);
    }

    #[test]
    fn negative_indices_count_back_from_the_last_vertex() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 0 0 1\nf 1 -1 2\n";
        let m = parse_obj(text, "n.obj").unwrap().mesh;
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 3, 1]]);
    }

    #[test]
    fn an_ngon_is_fanned_and_corners_are_welded_by_their_index_triples() {
        let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nvt 0 0\nvt 1 0\nvn 0 0 2\n\
                    f 1/1/1 2/2/1 3/1/1 4/1/1 5/1/1\nf 1/2/1 2/2/1 3/1/1\n";
        let m = parse_obj(text, "p.obj").unwrap().mesh;
        assert_eq!(m.triangles[..3], [[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        // 1/2/1 differs from 1/1/1 in its uv: a new vertex; 2/2/1 and 3/1/1 are reused.
        assert_eq!(m.triangles[3], [5, 1, 2]);
        assert_eq!(m.positions_m.len(), 6);
        assert_eq!(m.uvs.as_ref().unwrap()[5], [1.0, 0.0]);
        assert_eq!(m.normals.as_ref().unwrap()[0], [0.0, 0.0, 1.0], "normals are normalised");
    }

    #[test]
    fn a_malformed_line_is_named() {
        let e = parse_obj("v 0 0 0\nv 1 0 0\nv 0 x 0\n", "bad.obj").unwrap_err();
        assert_eq!(e, MeshError::Syntax { file: "bad.obj".into(), line: 3, reason: "`v`: `x` is not a number".into() });
        let e = parse_obj("v 0 0 0\n\nf 1 2\n", "bad.obj").unwrap_err();
        assert!(e.to_string().starts_with("bad.obj:3: "), "{e}");
        let e = parse_obj("v 0 0 0\nf 1 1 4\n", "bad.obj").unwrap_err();
        assert!(e.to_string().contains("bad.obj:2:") && e.to_string().contains("index 4"), "{e}");
        let e = parse_obj("v 0 0 0\nf 1 0 1\n", "bad.obj").unwrap_err();
        assert!(e.to_string().contains("index 0"), "{e}");
    }

    #[test]
    fn uvs_on_only_some_corners_are_dropped_with_a_note() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3\n";
        let m = parse_obj(text, "m.obj").unwrap();
        assert_eq!(m.mesh.uvs, None);
        assert!(m.notes.iter().any(|n| n.contains("texture coordinates dropped")));
    }
}
