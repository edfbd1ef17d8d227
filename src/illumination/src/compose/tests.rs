use super::*;
use crate::levels::{gamma_with_knee_response, LevelRange};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};
use vilcap_scene::calibration::{Mixing, Pose, ScreenGeometry, ScreenPlane, MIXING_FORMAT_VERSION, SCREEN_FORMAT_VERSION};
use vilcap_scene::probe::{texel_direction, LatLongProbe};

const W: u32 = 128;
const H: u32 = 96;

/// A 1.22 × 0.91 m screen 1 m along +y from the object, facing it; image rows go up.
pub(crate) fn plane_screen(w: u32, h: u32) -> ScreenGeometry {
    let (sx, sy) = (1.22 / f64::from(w), 0.91 / f64::from(h));
    let (cx, cy) = ((f64::from(w) - 1.0) / 2.0, (f64::from(h) - 1.0) / 2.0);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        nalgebra::Vector3::new(1.0, 0.0, 0.0),
        nalgebra::Vector3::new(0.0, 0.0, 1.0),
        nalgebra::Vector3::new(0.0, -1.0, 0.0),
    ]));
    let world_from_plane = Isometry3::from_parts(Translation3::new(0.0, 1.0, 0.0), UnitQuaternion::from_rotation_matrix(&rot));
    ScreenGeometry {
        format_version: SCREEN_FORMAT_VERSION,
        projector_width_px: w,
        projector_height_px: h,
        planes: vec![ScreenPlane {
            world_from_plane: Pose::from_isometry(&world_from_plane),
            plane_m_from_projector_px: Some([[sx, 0.0, -sx * cx], [0.0, sy, -sy * cy], [0.0, 0.0, 1.0]]),
        }],
        fold: None,
        dense_map: None,
    }
}

fn identity_mixing(scale: f64) -> Mixing {
    Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: [[scale, 0.0, 0.0], [0.0, scale, 0.0], [0.0, 0.0, scale]] }
}

fn single_level(probe: &LatLongProbe) -> ProbeMips {
    ProbeMips {
        levels: vec![MipLevel {
            width: probe.width() as u32,
            height: probe.height() as u32,
            rgba: probe.rgb().iter().map(|c| [c[0], c[1], c[2], 1.0]).collect(),
        }],
    }
}

fn identity_pose() -> FramePose {
    FramePose::new(&Isometry3::identity(), Point3::origin(), &Rotation3::identity())
}

fn all_levels(screen: &ScreenPixels, setup: &ComposeSetup, mips: &ProbeMips, mask: Option<&[u8]>) -> Vec<ComposedFrame> {
    (setup.range.min..=setup.range.max)
        .map(|l| compose_frame(screen, setup, &identity_pose(), mips, mask, &vec![Some(l); setup.regions.len()]).unwrap())
        .collect()
}

fn shown(frames: &[ComposedFrame], setup: &ComposeSetup, pixel: usize, primary: usize) -> f64 {
    frames
        .iter()
        .enumerate()
        .map(|(i, f)| 10f64.powi(setup.range.min + i as i32) * f64::from(setup.showable.value(primary, f.rgb[3 * pixel + primary])))
        .sum()
}

#[test]
fn a_constant_probe_is_shown_as_the_constant_at_every_pixel_and_level_sum() {
    let screen = ScreenPixels::from_calibration(&plane_screen(W, H), None, RegionGrid { columns: 2, rows: 2 }).unwrap();
    let range = LevelRange::new(-2, 3).unwrap();
    let value = [2.5f32, 0.3, 40.0];
    // M = 2 counts/s per unit response, S_l = 4 for every region: q = 4 · value / 2.
    let setup = ComposeSetup::new(&identity_mixing(2.0), &gamma_with_knee_response(2.2, 0.06), None, &[4.0; 4], range).unwrap();
    let mips = single_level(&LatLongProbe::constant(64, 32, value).unwrap());
    let frames = all_levels(&screen, &setup, &mips, None);
    for pixel in [0usize, 17, (W * H / 2) as usize, (W * H - 1) as usize] {
        for k in 0..3 {
            let want = 2.0 * f64::from(value[k]);
            let got = shown(&frames, &setup, pixel, k);
            assert!((got - want).abs() <= 2e-3 * want, "pixel {pixel} primary {k}: {got} vs {want}");
        }
    }
    assert_eq!(frames[0].counts.clipped, [0, 0, 0]);
}

#[test]
fn a_hot_probe_texel_lights_the_pixels_whose_rays_point_at_it() {
    let (pw, ph) = (256usize, 128usize);
    // The texel in the direction of the screen point of projector pixel (90, 30).
    let screen_geo = plane_screen(W, H);
    let s = screen_geo.screen_point_m(nalgebra::Point2::new(90.0, 30.0)).unwrap();
    let target = s.coords.normalize();
    let (u, v) = vilcap_scene::probe::uv_from_direction([target.x, target.y, target.z]).unwrap();
    let (row, col) = ((v * ph as f64) as usize, (u * pw as f64) as usize);
    let hot = texel_direction(row, col, pw, ph);
    let mut rgb = vec![[0f32; 3]; pw * ph];
    rgb[row * pw + col] = [100.0; 3];
    let probe = LatLongProbe::new(pw, ph, rgb).unwrap();
    let screen = ScreenPixels::from_calibration(&screen_geo, None, RegionGrid { columns: 1, rows: 1 }).unwrap();
    let setup = ComposeSetup::new(&identity_mixing(1.0), &gamma_with_knee_response(2.2, 0.06), None, &[1.0], LevelRange::new(-2, 3).unwrap()).unwrap();
    let frames = all_levels(&screen, &setup, &single_level(&probe), None);
    let mut centroid = nalgebra::Vector3::zeros();
    for i in 0..(W * H) as usize {
        let weight = shown(&frames, &setup, i, 1);
        let p = screen.point_m[i];
        centroid += nalgebra::Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64).normalize() * weight;
    }
    assert!(centroid.norm() > 0.0, "nothing lit");
    let error_deg = centroid.normalize().dot(&nalgebra::Vector3::from(hot)).clamp(-1.0, 1.0).acos().to_degrees();
    assert!(error_deg < 0.2, "{error_deg}°");
}

#[test]
fn masked_pixels_and_regions_without_a_level_show_nothing() {
    let screen = ScreenPixels::from_calibration(&plane_screen(W, H), None, RegionGrid { columns: 2, rows: 1 }).unwrap();
    let setup = ComposeSetup::new(&identity_mixing(1.0), &gamma_with_knee_response(2.2, 0.06), None, &[1.0, 1.0], LevelRange::new(-1, 1).unwrap()).unwrap();
    let mips = single_level(&LatLongProbe::constant(32, 16, [0.5; 3]).unwrap());
    let mut mask = vec![1u8; (W * H) as usize];
    mask[5] = 0;
    let frame = compose_frame(&screen, &setup, &identity_pose(), &mips, Some(&mask), &[Some(0), None]).unwrap();
    assert_eq!(&frame.rgb[15..18], &[0, 0, 0]);
    assert!(frame.rgb[0] > 0, "region 0 at its level shows the value");
    let right = 3 * (W as usize - 1);
    assert_eq!(&frame.rgb[right..right + 3], &[0, 0, 0], "region 1 shows nothing");
}

#[test]
fn out_of_gamut_colours_are_counted_and_empty_levels_found() {
    let screen = ScreenPixels::from_calibration(&plane_screen(32, 24), None, RegionGrid { columns: 1, rows: 1 }).unwrap();
    // A mixing whose inverse makes pure probe red need negative green.
    let mixing = Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: [[1.0, 0.3, 0.0], [0.2, 1.0, 0.1], [0.0, 0.1, 1.0]] };
    let setup = ComposeSetup::new(&mixing, &gamma_with_knee_response(2.2, 0.06), None, &[1.0], LevelRange::new(-2, 1).unwrap()).unwrap();
    let mips = single_level(&LatLongProbe::constant(16, 8, [0.5, 0.0, 0.0]).unwrap());
    let occupancy = level_occupancy(&screen, &setup, &identity_pose(), &mips, None).unwrap();
    assert_eq!(occupancy.counts.values, 32 * 24);
    assert_eq!(occupancy.counts.out_of_gamut[1], 32 * 24);
    // 0.5 starts at level 0: nothing at level 1.
    assert!(occupancy.is_empty(0, 3));
    assert!(!occupancy.is_empty(0, 2));
}

#[test]
fn bad_setups_are_refused() {
    let singular = Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: [[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };
    let range = LevelRange::new(0, 1).unwrap();
    let g = gamma_with_knee_response(2.2, 0.06);
    assert_eq!(ComposeSetup::new(&singular, &g, None, &[1.0], range), Err(ComposeError::SingularMixing));
    assert!(matches!(ComposeSetup::new(&identity_mixing(1.0), &g, None, &[0.0], range), Err(ComposeError::RegionScale { region: 0, .. })));
    assert!(ScreenPixels::from_calibration(&plane_screen(8, 8), None, RegionGrid { columns: 9, rows: 1 }).is_err());
}

#[test]
fn a_response_with_a_black_offset_and_a_scale_is_inverted_relative_to_black() {
    // g(0) = 0.05, g(1) = 2: the screen shows G M (g(k) − g(0)) above a black frame.
    let mut response = gamma_with_knee_response(2.2, 0.06);
    for t in [&mut response.red_rel, &mut response.green_rel, &mut response.blue_rel] {
        for v in t.iter_mut() {
            *v = 0.05 + 1.95 * *v;
        }
    }
    let screen = ScreenPixels::from_calibration(&plane_screen(16, 12), None, RegionGrid { columns: 1, rows: 1 }).unwrap();
    let range = LevelRange::new(-2, 2).unwrap();
    let mixing = Mixing { format_version: MIXING_FORMAT_VERSION, camera_from_projector: [[3.0, 0.4, 0.1], [0.5, 2.5, 0.3], [0.1, 0.2, 2.0]] };
    let setup = ComposeSetup::new(&mixing, &response, None, &[2.0], range).unwrap();
    let value = [0.7f32, 1.3, 0.4];
    let mips = single_level(&LatLongProbe::constant(16, 8, value).unwrap());
    let frames = all_levels(&screen, &setup, &mips, None);
    let tables = [&response.red_rel, &response.green_rel, &response.blue_rel];
    let mut camera = [0f64; 3];
    for (li, f) in frames.iter().enumerate() {
        let scale = 10f64.powi(range.min + li as i32);
        for c in 0..3 {
            let above_black = tables[c][f.rgb[3 * 40 + c] as usize] - tables[c][0];
            for r in 0..3 {
                camera[r] += scale * mixing.camera_from_projector[r][c] * above_black;
            }
        }
    }
    for r in 0..3 {
        let want = 2.0 * f64::from(value[r]);
        assert!((camera[r] - want).abs() < 2e-3 * want, "channel {r}: {} vs {want}", camera[r]);
    }
}

/// `π F` of a point facing the centre of an `a × b` rectangle at distance `c`: four
/// corner rectangles' form factors (the parallel-plane formula).
fn cosine_solid_angle_sr(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / 2.0 / c, b / 2.0 / c);
    let corner = (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan() + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan()) / (2.0 * std::f64::consts::PI);
    4.0 * corner * std::f64::consts::PI
}

#[test]
fn level_light_sums_to_the_screen_radiance_over_the_cosine_weighted_window() {
    let screen = ScreenPixels::from_calibration(&plane_screen(W, H), None, RegionGrid { columns: 2, rows: 2 }).unwrap();
    let range = LevelRange::new(-2, 3).unwrap();
    let value = [2.5f32, 0.3, 40.0];
    let setup = ComposeSetup::new(&identity_mixing(2.0), &gamma_with_knee_response(2.2, 0.06), None, &[4.0; 4], range).unwrap();
    let mips = single_level(&LatLongProbe::constant(64, 32, value).unwrap());
    // M D with D = 1 (this response spans 0..1): M itself; a black of one count/s.
    let light = ScreenLight { camera_from_showable: [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]], black_rgb: [1.0; 3] };
    let normals = [[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]];
    let got = level_light(&screen, &setup, &identity_pose(), &mips, None, &light, LightSamples { normals_world: &normals, stride_px: 1 }).unwrap();
    let window = cosine_solid_angle_sr(1.22, 0.91, 1.0);
    for ch in 0..3 {
        // Screen radiance S · value over the window, whatever level shows it.
        let total: f64 = (0..4).map(|r| (0..range.count()).map(|li| 10f64.powi(range.min + li as i32) * got.lit[r][li][0][ch]).sum::<f64>()).sum();
        let want = 4.0 * f64::from(value[ch]) * window;
        assert!((total - want).abs() <= 3e-3 * want, "channel {ch}: {total} vs {want}");
        let behind: f64 = (0..4).flat_map(|r| got.lit[r].iter().map(|l| l[1][ch])).sum();
        assert_eq!(behind, 0.0, "a normal facing away sees nothing");
        assert!((got.black[0][ch] - window).abs() <= 3e-3 * window, "black {} vs {window}", got.black[0][ch]);
    }
    // Each of four equal quadrants holds a quarter of the light.
    let region_total = |r: usize| (0..range.count()).map(|li| 10f64.powi(range.min + li as i32) * got.lit[r][li][0][1]).sum::<f64>();
    for r in 1..4 {
        assert!((region_total(r) - region_total(0)).abs() <= 1e-3 * region_total(0));
    }
    // Every region shows its level 0 (the smallest value, 0.3 · 4/2, is below 10) on
    // every pixel; level 3 nowhere (the largest, 80, is below 10³).
    let level_index = |l: i32| (l - range.min) as usize;
    assert!((0..4).all(|r| got.lit_pixels[r][level_index(0)] == u64::from(W * H / 4)), "{:?}", got.lit_pixels);
    assert!((0..4).all(|r| got.lit_pixels[r][level_index(3)] == 0), "{:?}", got.lit_pixels);
    // A coarser stride stands for the same light.
    let coarse = level_light(&screen, &setup, &identity_pose(), &mips, None, &light, LightSamples { normals_world: &normals, stride_px: 4 }).unwrap();
    assert!((coarse.black[0][0] - window).abs() <= 1e-2 * window);
}
