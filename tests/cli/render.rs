//! `vilcap render SLF --view … --out DIR`: an SLF file drawn headless, checked against
//! the function the SLF was built from.

use crate::support::vilcap_cmd;
use vilcap_slf::surface::{PointModelConfig, PositionedField, SurfaceGeometry, VertexView, WlsField};
use vilcap_slf::wls::{centres, Basis, Layout, PointFitConfig};

/// A unit sphere's radiance toward the eye: brighter toward +x, a broad lobe about +z.
fn truth(p: [f64; 3], eye: [f64; 3]) -> [f64; 3] {
    let d = unit([eye[0] - p[0], eye[1] - p[1], eye[2] - p[2]]);
    let lobe = (p[0] * d[0] + p[1] * d[1] + p[2] * d[2]).max(0.0).powi(2);
    let v = 0.4 + 0.2 * p[0] + 0.3 * lobe;
    [v, 0.8 * v, 0.5 * v]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / n)
}

/// The scene crate's UV sphere (radius 1) as the SLF core's surface.
fn sphere(rings: u32, segments: u32) -> SurfaceGeometry {
    let mesh = vilcap_scene::mesh::builtin::uv_sphere(1.0, segments, rings);
    let normals = mesh.normals.clone().expect("the built-in sphere has normals");
    SurfaceGeometry::new(mesh.positions_m, &normals, mesh.triangles).unwrap()
}

fn write_slf(dir: &std::path::Path) {
    let g = sphere(24, 36);
    let layout = Layout::ConcentricDisk { rings: 4 };
    let config = PointModelConfig::Centres(PointFitConfig { basis: Basis::Linear, support: 2.0 * layout.spacing(), centres: centres(layout).unwrap() });
    let g2 = g.clone();
    let mut field = PositionedField::new(move || WlsField::new(g2.clone(), config.clone()));
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for image in 0..150 {
        let z = -0.2 + 1.2 * (image as f64 + 0.5) / 150.0;
        let r = (1.0 - z.min(1.0).powi(2)).sqrt();
        let eye = [5.0 * r * (golden * image as f64).cos(), 5.0 * r * (golden * image as f64).sin(), 5.0 * z];
        let seen: Vec<bool> = g.positions_m.iter().map(|p| p[0] * (eye[0] - p[0]) + p[1] * (eye[1] - p[1]) + p[2] * (eye[2] - p[2]) > 0.1).collect();
        let radiance: Vec<[f64; 3]> = g.positions_m.iter().map(|p| truth(*p, eye)).collect();
        field.incorporate("cam0", &VertexView { image, eye_m: eye, radiance: &radiance, seen: &seen }).unwrap();
    }
    field.finish().unwrap();
    vilcap_slf::format::write_snapshot(dir, &field.snapshot().unwrap().unwrap()).unwrap();
}

#[test]
fn an_slf_renders_headless_to_exr_and_png_as_the_function_it_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let slf = tmp.path().join("run").join("slf");
    write_slf(&slf);
    let out_dir = tmp.path().join("views");
    let run = tmp.path().join("run");
    let out = vilcap_cmd(tmp.path(), &["render", run.to_str().unwrap(), "--view", "30,35", "--view", "-120,10", "--size-px", "96", "--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("view 1 (azimuth -120.0°, elevation 10.0°)"), "{said}");
    for (k, (az, el)) in [(30f64, 35f64), (-120.0, 10.0)].into_iter().enumerate() {
        let exr = vilcap::records::read_exr_channels(&out_dir.join(format!("view-{k}.exr"))).unwrap();
        assert_eq!((exr.width, exr.height), (96, 96));
        let (r, g) = (exr.channel("R").unwrap(), exr.channel("G").unwrap());
        let object = r.iter().filter(|v| **v > 0.0).count();
        assert!(object > 96 * 96 / 4, "view {k}: {object} lit pixels");
        // The centre pixel sees the sphere's point facing the camera, from distance 4
        // bounding radii (the default).
        let (az, el) = (az.to_radians(), el.to_radians());
        let d = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let want = truth(d, d.map(|x| 4.0 * x));
        let centre = 48 * 96 + 48;
        assert!((r[centre] as f64 - want[0]).abs() < 0.03 * want[0], "view {k}: R {} against {}", r[centre], want[0]);
        assert!((g[centre] as f64 - want[1]).abs() < 0.03 * want[1], "view {k}: G {} against {}", g[centre], want[1]);
        let png = image::open(out_dir.join(format!("view-{k}.png"))).unwrap().to_rgb8();
        assert_eq!(png.dimensions(), (96, 96));
        assert!(png.get_pixel(48, 48).0[0] > 100, "the preview's centre is dark");
    }
}

#[test]
fn render_refuses_a_folder_without_an_slf_and_a_bad_view() {
    let tmp = tempfile::tempdir().unwrap();
    let out = vilcap_cmd(tmp.path(), &["render", tmp.path().to_str().unwrap(), "--out", tmp.path().join("o").to_str().unwrap()]).output().unwrap();
    assert_ne!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("slf.json"), "{err}");
    let out = vilcap_cmd(tmp.path(), &["render", tmp.path().to_str().unwrap(), "--view", "30", "--out", "o"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--view 30: expected AZIMUTH_DEG,ELEVATION_DEG"), "{err}");
}
