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

/// `√Σ(ŷ − H)² / √ΣH²` over the object pixels where `H` is valid and the SLF has data,
/// and how many of the object's pixels those are.
fn image_error(image: &vilcap::slf_render::SlfImage, value: &[f32], valid: &[f32]) -> (f64, f64) {
    let (mut e2, mut y2, mut compared) = (0.0, 0.0, 0);
    for i in 0..value.len() {
        if image.object[i] && valid[i] > 0.5 && image.rgb[i][1] > 0.0 {
            e2 += (image.rgb[i][1] as f64 - value[i] as f64).powi(2);
            y2 += (value[i] as f64).powi(2);
            compared += 1;
        }
    }
    let object = image.object.iter().filter(|o| **o).count().max(1);
    ((e2 / y2).sqrt(), compared as f64 / object as f64)
}

#[test]
fn the_demo_dry_run_leaves_an_slf_that_gives_its_pose_images_back() {
    use vilcap::records::{read_exr_channels, read_journal, Document, EventData, RunDir};
    use vilcap_slf::sampling::{HdrImage, Sampler, SamplingConfig};
    use vilcap_slf::surface::SurfaceLightField;
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    let out = vilcap_cmd(&runs, &["dry-run"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let run = crate::support::only_run(&runs);
    let snapshot = vilcap_slf::format::read_snapshot(&run.join("slf")).unwrap();
    assert_eq!(snapshot.images, 12, "one image per pose and camera");
    assert_eq!(snapshot.parts.len(), 1);
    // ψ per vertex beside it: known everywhere, below its maximum where the poses saw
    // the object, at it (never seen) elsewhere.
    let quality = vilcap_slf::format::read_snapshot_with_quality(&run.join("slf")).unwrap().1.expect("the run's SLF carries no ψ");
    assert_eq!(quality.vertex_count(), snapshot.vertex_count());
    let max = vilcap_slf::format::PSI_MAX as f32;
    let seen = quality.psi.iter().filter(|p| **p < max - 1e-3).count();
    assert!(quality.psi.iter().all(|p| !p.is_nan()) && seen > snapshot.vertex_count() / 10 && seen < snapshot.vertex_count(), "{seen} of {} vertices below ψ's maximum", snapshot.vertex_count());

    let seq = vilcap::plan::SequenceSource::embedded_demo();
    let opts = vilcap::plan::CompileOptions { dry_run: true, calibration_root: crate::support::calibration_root().into() };
    let rig = vilcap::plan::resolve_rig(&seq, &opts).unwrap();
    let slf_rig = vilcap::slf_stream::SlfRig::for_twin(&rig.rig, rig.world.as_ref().unwrap()).unwrap();
    let journal = read_journal(&RunDir::open(&run).unwrap().journal_path()).unwrap();
    let docs = journal.committed();
    let pose_image = |pose: usize| {
        let file = docs
            .iter()
            .find_map(|d| match d {
                Document::Event(e) if e.pose_index == pose => match &e.data {
                    EventData::PoseResult { file, .. } => Some(file.clone()),
                    _ => None,
                },
                _ => None,
            })
            .unwrap();
        let pan_tilt = docs.iter().find_map(|d| if let Document::Checkpoint(c) = d { (c.pose_index == pose).then_some(c.pan_tilt) } else { None }).unwrap();
        (read_exr_channels(&run.join(&file)).unwrap(), pan_tilt)
    };
    for pose in 0..12 {
        let (h, pan_tilt) = pose_image(pose);
        let (value, valid) = (h.channel("H").unwrap(), h.channel("valid").unwrap());
        let camera = slf_rig.board_camera("cam0", pan_tilt).unwrap();
        // The geometry chain on its own: one pose's image into a field of its own, drawn
        // from where it was taken, gives the image back (the mesh is the scan copy, so
        // not exactly).
        let mut sampler = Sampler::new(SamplingConfig::default()).unwrap();
        let rgb: Vec<[f32; 3]> = value.iter().map(|v| [*v; 3]).collect();
        let ok: Vec<bool> = valid.iter().map(|v| *v > 0.5).collect();
        let image = HdrImage { width: h.width as usize, height: h.height as usize, rgb: &rgb, valid: &ok, variance: None };
        sampler.sample(&slf_rig.geometry, &slf_rig.pinhole("cam0", pan_tilt).unwrap(), &image).unwrap();
        let layout = vilcap::slf_stream::stream_layout();
        let config = vilcap_slf::surface::PointModelConfig::Centres(vilcap_slf::wls::PointFitConfig {
            basis: vilcap_slf::wls::Basis::Linear,
            support: 2.0 * layout.spacing(),
            centres: vilcap_slf::wls::centres(layout).unwrap(),
        });
        let mut one = vilcap_slf::surface::WlsField::new(slf_rig.geometry.clone(), config).unwrap();
        one.incorporate(&sampler.view(0)).unwrap();
        let single = vilcap_slf::format::SlfSnapshot {
            sequence: 1,
            images: 1,
            geometry: slf_rig.geometry.snapshot(),
            parts: vec![vilcap_slf::format::PartSnapshot { camera_position: "cam0".into(), model: one.snapshot_model().unwrap() }],
        };
        let (error, share) = image_error(&vilcap::slf_render::render(&single, &camera).unwrap(), value, valid);
        assert!(share > 0.9 && error < 0.12, "pose {pose} alone: {share} of the object compared, error {error}");
        // The run's SLF, all twelve images: a sparse set whose neighbours are lit by
        // other windows (image-formation.md), so it is smoothed across poses; it still
        // holds data wherever a pose saw the object.
        let (error, share) = image_error(&vilcap::slf_render::render(&snapshot, &camera).unwrap(), value, valid);
        assert!(share > 0.9 && error.is_finite(), "pose {pose}: the run's SLF has data for {share} of the object (error {error})");
    }
}

const TWO_POSES_ON_THE_TWIN: &str = r#"
format_version = 1
name = "slf-resume"
rig = "sim"
seed = 5
settle_secs = 0.1
speed_deg_per_sec = 40.0
accel_deg_per_sec2 = 80.0

[[patterns]]
name = "white"
drive = [1.0, 1.0, 1.0]
exposure_secs = 0.01
weight = 1.0

[[segments]]
kind = "views"
views_deg = [[-30.0, 0.0], [30.0, 10.0]]
"#;

fn slf_files(run: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> =
        std::fs::read_dir(run.join("slf")).unwrap().flatten().map(|e| (e.file_name().to_string_lossy().to_string(), std::fs::read(e.path()).unwrap())).collect();
    out.sort();
    out
}

#[test]
fn a_run_killed_after_a_commit_resumes_to_the_slf_of_an_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let seq = tmp.path().join("two.toml");
    std::fs::write(&seq, TWO_POSES_ON_THE_TWIN).unwrap();
    let seq = seq.to_str().unwrap();
    let reference = tmp.path().join("reference");
    let out = vilcap_cmd(&reference, &["dry-run", seq]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let expected = slf_files(&crate::support::only_run(&reference));
    assert_eq!(vilcap_slf::format::read_snapshot(&crate::support::only_run(&reference).join("slf")).unwrap().images, 2);

    // Killed after pose 0 is committed and before the SLF took it in: the resumed run
    // takes it in from its pose result.
    let root = tmp.path().join("crashed");
    let crashed = vilcap_cmd(&root, &["dry-run", seq]).env("VILCAP_CRASH_AT", "engine.after-commit:1").status().unwrap();
    assert!(!crashed.success(), "the hook must kill the run");
    let run = crate::support::only_run(&root);
    let out = vilcap_cmd(&root, &["resume", run.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let got = slf_files(&run);
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(names(&got), names(&expected));
    assert!(got == expected, "the resumed run's SLF differs from the uninterrupted run's");
}

#[test]
fn an_adaptive_segment_chooses_by_the_slf_quality_heuristic_on_the_twin() {
    let tmp = tempfile::tempdir().unwrap();
    let seq = tmp.path().join("adaptive.toml");
    // Two views from one side, then one of a candidate beside them and one opposite:
    // the object's far side is unsampled, so ψ points there.
    let text = TWO_POSES_ON_THE_TWIN.replace("name = \"slf-resume\"", "name = \"slf-adaptive\"")
        + "\n[[segments]]\nkind = \"adaptive\"\ncount = 2\nchooser = \"slf-quality\"\nviews_deg = [[-25.0, 5.0], [150.0, 10.0], [20.0, 0.0]]\n";
    std::fs::write(&seq, text).unwrap();
    let runs = tmp.path().join("runs");
    let out = vilcap_cmd(&runs, &["dry-run", seq.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let run = crate::support::only_run(&runs);
    let journal = vilcap::records::read_journal(&vilcap::records::RunDir::open(&run).unwrap().journal_path()).unwrap();
    let picks: Vec<usize> = journal.committed().iter().filter_map(|d| if let vilcap::records::Document::Choice(c) = d { Some(c.candidate_index) } else { None }).collect();
    assert_eq!(picks.len(), 2, "{picks:?}");
    assert_eq!(picks[0], 1, "the first adaptive view is the one opposite what was seen: {picks:?}");
    assert_eq!(vilcap_slf::format::read_snapshot(&run.join("slf")).unwrap().images, 4);
}
