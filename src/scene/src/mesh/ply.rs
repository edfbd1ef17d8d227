//! PLY, ascii and binary (little- and big-endian). From `vertex`: x y z, optionally
//! nx ny nz and a uv pair (u v, s t, texture_u texture_v or texture_s texture_t); from
//! `face`: the `vertex_indices` (or `vertex_index`) list, fan-triangulated. Every other
//! property and element is read by its declared type and dropped, so a colour or a
//! confidence value does not shift what follows.

use super::error::MeshError;
use super::geometry::{normalized, Mesh};
use super::load::LoadedMesh;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Encoding {
    Ascii,
    Binary { little_endian: bool },
}

/// One element instance as read: scalars in declaration order, lists alongside.
enum Value {
    Scalar(f64),
    List(Vec<f64>),
}

pub fn parse_ply(bytes: &[u8], file: &str) -> Result<LoadedMesh, MeshError> {
    let syntax = |line: usize, reason: String| MeshError::Syntax { file: file.to_string(), line, reason };
    let (encoding, elements, body_start, header_lines) = parse_header(bytes, file)?;
    let mut body: Box<dyn Source> = match encoding {
        Encoding::Ascii => Box::new(AsciiSource::new(&bytes[body_start..], header_lines)),
        Encoding::Binary { little_endian } => {
            Box::new(BinarySource { bytes: &bytes[body_start..], pos: 0, little_endian })
        }
    };

    let mut notes = Vec::new();
    let mut mesh = Mesh::default();
    let mut vertex_seen = false;
    for el in &elements {
        let layout = Layout::of(el);
        if el.name == "vertex" {
            vertex_seen = true;
            let Some([x, y, z]) = layout.xyz else {
                return Err(MeshError::Format {
                    file: file.into(),
                    reason: "`element vertex` has no x, y, z properties".into(),
                });
            };
            let mut normals = layout.normal.map(|_| Vec::new());
            let mut uvs = layout.uv.map(|_| Vec::new());
            for index in 0..el.count {
                let row = read_row(&mut *body, el, index, file)?;
                let s = |k: usize| match row[k] {
                    Value::Scalar(x) => x,
                    Value::List(_) => f64::NAN, // Layout only picks scalar properties.
                };
                mesh.positions_m.push([s(x), s(y), s(z)]);
                if let (Some(ns), Some([a, b, c])) = (normals.as_mut(), layout.normal) {
                    let n = [s(a), s(b), s(c)];
                    ns.push(normalized(n).unwrap_or(n));
                }
                if let (Some(uv), Some([a, b])) = (uvs.as_mut(), layout.uv) {
                    uv.push([s(a), s(b)]);
                }
            }
            mesh.normals = normals;
            mesh.uvs = uvs;
        } else if el.name == "face" {
            let Some(list) = layout.indices else {
                return Err(MeshError::Format {
                    file: file.into(),
                    reason: "`element face` has no `vertex_indices` list".into(),
                });
            };
            for index in 0..el.count {
                let line = body.line();
                let row = read_row(&mut *body, el, index, file)?;
                // Layout found a list there; this only keeps `parse_ply` free of a panic path.
                let Value::List(ids) = &row[list] else {
                    return Err(MeshError::Element {
                        file: file.into(),
                        element: "face".into(),
                        index,
                        reason: "vertex_indices is not a list".into(),
                    });
                };
                let place = |reason: String| match line {
                    Some(l) => syntax(l, format!("face {index}: {reason}")),
                    None => MeshError::Element { file: file.into(), element: "face".into(), index, reason },
                };
                if ids.len() < 3 {
                    return Err(place(format!("has {} vertex indices; a face needs at least 3", ids.len())));
                }
                let ids = ids
                    .iter()
                    .map(|&i| {
                        if i >= 0.0 && i <= u32::MAX as f64 && i.fract() == 0.0 {
                            Ok(i as u32)
                        } else {
                            Err(place(format!("vertex index {i} is not a valid index")))
                        }
                    })
                    .collect::<Result<Vec<u32>, _>>()?;
                for k in 1..ids.len() - 1 {
                    mesh.triangles.push([ids[0], ids[k], ids[k + 1]]);
                }
            }
        } else {
            for index in 0..el.count {
                read_row(&mut *body, el, index, file)?;
            }
            notes.push(format!("ignored element `{}` ({} entries)", el.name, el.count));
        }
    }
    if !vertex_seen {
        return Err(MeshError::Format { file: file.into(), reason: "no `element vertex` in the header".into() });
    }
    Ok(LoadedMesh { mesh, file: file.to_string(), notes })
}

/// Where the properties we use sit in a row.
struct Layout {
    xyz: Option<[usize; 3]>,
    normal: Option<[usize; 3]>,
    uv: Option<[usize; 2]>,
    indices: Option<usize>,
}

impl Layout {
    fn of(el: &Element) -> Layout {
        let scalar = |name: &str| el.props.iter().position(|p| p.name == name && matches!(p.kind, Kind::Scalar(_)));
        let three = |a, b, c| Some([scalar(a)?, scalar(b)?, scalar(c)?]);
        let uv = [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")]
            .iter()
            .find_map(|(a, b)| Some([scalar(a)?, scalar(b)?]));
        let indices = el.props.iter().position(|p| {
            (p.name == "vertex_indices" || p.name == "vertex_index") && matches!(p.kind, Kind::List { .. })
        });
        Layout { xyz: three("x", "y", "z"), normal: three("nx", "ny", "nz"), uv, indices }
    }
}

/// The header: encoding, elements, where the body starts, and how many lines the header
/// took (ascii body lines are numbered after it).
fn parse_header(bytes: &[u8], file: &str) -> Result<(Encoding, Vec<Element>, usize, usize), MeshError> {
    let syntax = |line: usize, reason: String| MeshError::Syntax { file: file.to_string(), line, reason };
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(len) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(syntax(line_no + 1, "the header does not end with `end_header`".into()));
        };
        line_no += 1;
        let line = String::from_utf8_lossy(&bytes[pos..pos + len]);
        let line = line.trim_end_matches('\r').trim();
        pos += len + 1;
        let t: Vec<&str> = line.split_whitespace().collect();
        if line_no == 1 {
            if line != "ply" {
                return Err(syntax(1, "not a PLY file: the first line is not `ply`".into()));
            }
            continue;
        }
        match t.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match t.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::Binary { little_endian: true },
                    Some("binary_big_endian") => Encoding::Binary { little_endian: false },
                    other => return Err(syntax(line_no, format!("unknown PLY format {other:?}"))),
                });
            }
            Some("element") => {
                let (Some(name), Some(count)) = (t.get(1), t.get(2).and_then(|c| c.parse::<usize>().ok())) else {
                    return Err(syntax(line_no, format!("`{line}`: expected `element <name> <count>`")));
                };
                elements.push(Element { name: name.to_string(), count, props: Vec::new() });
            }
            Some("property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(syntax(line_no, "`property` before any `element`".into()));
                };
                let ty = |k: usize| {
                    t.get(k)
                        .and_then(|s| Scalar::parse(s))
                        .ok_or_else(|| syntax(line_no, format!("`{line}`: unknown property type {:?}", t.get(k))))
                };
                let (kind, name_at) = if t.get(1) == Some(&"list") {
                    (Kind::List { count: ty(2)?, item: ty(3)? }, 4)
                } else {
                    (Kind::Scalar(ty(1)?), 2)
                };
                let Some(name) = t.get(name_at) else {
                    return Err(syntax(line_no, format!("`{line}`: property has no name")));
                };
                el.props.push(Property { name: name.to_string(), kind });
            }
            Some("end_header") => break,
            Some(other) => return Err(syntax(line_no, format!("unknown header keyword `{other}`"))),
        }
    }
    let Some(encoding) = encoding else {
        return Err(syntax(2, "no `format` line in the header".into()));
    };
    Ok((encoding, elements, pos, line_no))
}

fn read_row(src: &mut dyn Source, el: &Element, index: usize, file: &str) -> Result<Vec<Value>, MeshError> {
    src.begin_row();
    let mut row = Vec::with_capacity(el.props.len());
    let result: Result<(), String> = (|| {
        for p in &el.props {
            row.push(match p.kind {
                Kind::Scalar(s) => Value::Scalar(src.scalar(s, &p.name)?),
                Kind::List { count, item } => {
                    let n = src.scalar(count, &p.name)?;
                    if !(n >= 0.0 && n.fract() == 0.0) {
                        return Err(format!("`{}` list length {n} is not a count", p.name));
                    }
                    // No preallocation from the file's count: a corrupt one must not
                    // ask for gigabytes before the read fails.
                    let mut items = Vec::new();
                    for _ in 0..n as usize {
                        items.push(src.scalar(item, &p.name)?);
                    }
                    Value::List(items)
                }
            });
        }
        src.end_row()
    })();
    result.map_err(|reason| match src.line() {
        Some(line) => MeshError::Syntax { file: file.into(), line, reason: format!("{} {index}: {reason}", el.name) },
        None => MeshError::Element { file: file.into(), element: el.name.clone(), index, reason },
    })?;
    Ok(row)
}

/// The two body encodings behind one reader.
trait Source {
    fn begin_row(&mut self) {}
    fn scalar(&mut self, ty: Scalar, name: &str) -> Result<f64, String>;
    fn end_row(&mut self) -> Result<(), String> {
        Ok(())
    }
    /// The 1-based file line of the current row (ascii only).
    fn line(&self) -> Option<usize> {
        None
    }
}

struct BinarySource<'a> {
    bytes: &'a [u8],
    pos: usize,
    little_endian: bool,
}

impl Source for BinarySource<'_> {
    fn scalar(&mut self, ty: Scalar, name: &str) -> Result<f64, String> {
        let n = ty.size();
        let Some(b) = self.bytes.get(self.pos..self.pos + n) else {
            return Err(format!("the file ends at byte {} of the body, inside `{name}`", self.bytes.len()));
        };
        self.pos += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if !self.little_endian {
            a[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => a[0] as i8 as f64,
            Scalar::U8 => a[0] as f64,
            Scalar::I16 => i16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([a[0], a[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }
}

/// One element instance per line, as every writer we know does it.
struct AsciiSource<'a> {
    lines: std::iter::Peekable<std::str::Lines<'a>>,
    text_line: usize,
    tokens: Vec<&'a str>,
    next: usize,
}

impl<'a> AsciiSource<'a> {
    fn new(bytes: &'a [u8], header_lines: usize) -> Self {
        // Non-UTF-8 in an ascii body is a syntax fault; it shows as an unparsable token.
        let text =
            std::str::from_utf8(bytes).unwrap_or_else(|e| std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or(""));
        AsciiSource { lines: text.lines().peekable(), text_line: header_lines, tokens: Vec::new(), next: 0 }
    }
}

impl Source for AsciiSource<'_> {
    fn begin_row(&mut self) {
        self.tokens.clear();
        self.next = 0;
        // Blank lines between rows carry nothing.
        for l in self.lines.by_ref() {
            self.text_line += 1;
            let t: Vec<&str> = l.split_whitespace().collect();
            if !t.is_empty() {
                self.tokens = t;
                return;
            }
        }
        self.text_line += 1; // The row that is missing is past the last line.
    }
    fn scalar(&mut self, ty: Scalar, name: &str) -> Result<f64, String> {
        let Some(tok) = self.tokens.get(self.next) else {
            return Err(if self.tokens.is_empty() {
                "the file ends before this row".to_string()
            } else {
                format!("too few values: `{name}` is missing")
            });
        };
        self.next += 1;
        let v: f64 = tok.parse().map_err(|_| format!("`{name}`: `{tok}` is not a number"))?;
        let integer = !matches!(ty, Scalar::F32 | Scalar::F64);
        if integer && v.fract() != 0.0 {
            return Err(format!("`{name}`: `{tok}` is not an integer"));
        }
        Ok(v)
    }
    fn end_row(&mut self) -> Result<(), String> {
        if self.next < self.tokens.len() {
            return Err(format!("{} values more than the header declares", self.tokens.len() - self.next));
        }
        Ok(())
    }
    fn line(&self) -> Option<usize> {
        Some(self.text_line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::obj::parse_obj;
    use crate::mesh::test_fixtures::*;

    #[test]
    fn obj_ascii_ply_and_binary_ply_of_one_cube_load_equal() {
        let obj = parse_obj(&cube_obj(), "c.obj").unwrap().mesh;
        let ascii = parse_ply(cube_ply_ascii().as_bytes(), "c.ply").unwrap().mesh;
        let binary = parse_ply(&cube_ply_binary_le(), "cb.ply").unwrap().mesh;
        assert_eq!(ascii, cube_reference());
        assert_eq!(obj, ascii);
        assert_eq!(binary, ascii);
        assert_eq!(binary.content_hash(), obj.content_hash());
    }

    #[test]
    fn a_truncated_binary_ply_names_the_element() {
        let mut b = cube_ply_binary_le();
        b.truncate(b.len() - 5);
        let e = parse_ply(&b, "t.ply").unwrap_err();
        assert!(matches!(&e, MeshError::Element { element, index: 5, .. } if element == "face"), "{e}");
        assert!(e.to_string().starts_with("t.ply: face 5: the file ends"), "{e}");
        // Cut inside the vertices.
        let header_len = b.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        let e = parse_ply(&b[..header_len + 13 * 3 + 2], "t.ply").unwrap_err();
        assert!(matches!(&e, MeshError::Element { element, index: 3, .. } if element == "vertex"), "{e}");
    }

    #[test]
    fn ascii_ply_faults_name_the_line() {
        let text = cube_ply_ascii().replace("1 1 1 200", "1 one 1 200");
        let e = parse_ply(text.as_bytes(), "a.ply").unwrap_err();
        // 12 header lines; vertex 7 (the only 1 1 1) is on line 20.
        assert!(e.to_string().starts_with("a.ply:20: vertex 7: `y`: `one` is not a number"), "{e}");
        let short: String = cube_ply_ascii().lines().take(25).map(|l| format!("{l}\n")).collect();
        let e = parse_ply(short.as_bytes(), "a.ply").unwrap_err();
        assert!(e.to_string().contains("face 5") && e.to_string().contains("ends"), "{e}");
        let e = parse_ply(b"ply\nformat ascii 1.0\nelement vertex 1\n", "h.ply").unwrap_err();
        assert!(e.to_string().contains("end_header"), "{e}");
    }

    #[test]
    fn big_endian_normals_and_st_uvs_are_read() {
        let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
            property double z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float s\n\
            property float t\nelement face 1\nproperty list uchar uint vertex_index\nend_header\n"
            .to_vec();
        for (p, uv) in [([0.0, 0.0, 0.0], [0.0, 0.0]), ([1.0, 0.0, 0.0], [1.0, 0.0]), ([0.0, 1.0, 0.0], [0.0, 0.5])] {
            p.iter().for_each(|c: &f64| b.extend_from_slice(&c.to_be_bytes()));
            [0.0f32, 0.0, 3.0].iter().for_each(|c| b.extend_from_slice(&c.to_be_bytes()));
            uv.iter().for_each(|c: &f64| b.extend_from_slice(&(*c as f32).to_be_bytes()));
        }
        b.push(3);
        [0u32, 1, 2].iter().for_each(|i| b.extend_from_slice(&i.to_be_bytes()));
        let m = parse_ply(&b, "be.ply").unwrap().mesh;
        assert_eq!(m.triangles, vec![[0, 1, 2]]);
        assert_eq!(m.positions_m[1], [1.0, 0.0, 0.0]);
        assert_eq!(m.normals.unwrap()[2], [0.0, 0.0, 1.0]);
        assert_eq!(m.uvs.unwrap()[2], [0.0, 0.5]);
    }
}
