//! Probe patterns' frames: the probe composed for a pose at one level, through the
//! compositing shader (`vilcap-projector`'s GpuComposer), or through its CPU reference
//! where this machine has no GPU adapter at all (the same maths; the run says which).

use std::sync::Arc;

use nalgebra::{Isometry3, Point3};
use vilcap_illumination::compose::{compose_frame, level_light, ComposeSetup, FramePose, LevelLight, LightSamples, ProbeMips, RegionGrid, ScreenLight, ScreenPixels};
use vilcap_projector::compose::GpuComposer;
use vilcap_projector::{AdapterChoice, HeadlessConfig};
use vilcap_scene::probe::EnvRotation;

use crate::engine::PatternComposer;
use crate::plan::View;

/// Where the board is for a view (the rig's kinematics, calibrated or true).
pub type BoardPose = Box<dyn Fn(View) -> Isometry3<f64> + Send>;

pub struct ProbeFrames {
    screen: ScreenPixels,
    setup: ComposeSetup,
    mips: ProbeMips,
    env: EnvRotation,
    object_point_board_m: Point3<f64>,
    board_pose: BoardPose,
    gpu: Option<GpuComposer>,
    /// Why the CPU reference composes (no GPU adapter), for the run's log.
    pub cpu_reason: Option<String>,
    /// Projector masks (1 = lit) of the views that have one (a plan's directions
    /// poses); other views show every pixel.
    view_masks: Vec<(View, Vec<u8>)>,
    /// The index into `view_masks` the GPU composer holds.
    gpu_mask: Option<usize>,
    /// The screen's light in camera RGB, for predicting what each level lights.
    light: ScreenLight,
}

/// Reference normals in the board frame the level light is predicted on: the board's
/// up and four tilted 45° from it (an object's faces that a camera above sees).
const REFERENCE_NORMALS_BOARD: [[f64; 3]; 5] = [
    [0.0, 0.0, 1.0],
    [std::f64::consts::FRAC_1_SQRT_2, 0.0, std::f64::consts::FRAC_1_SQRT_2],
    [-std::f64::consts::FRAC_1_SQRT_2, 0.0, std::f64::consts::FRAC_1_SQRT_2],
    [0.0, std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2],
    [0.0, -std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2],
];
/// Every 4th projector pixel a side stands for its 4 × 4 in the prediction.
const LIGHT_STRIDE_PX: u32 = 4;

impl ProbeFrames {
    pub fn new(screen: ScreenPixels, setup: ComposeSetup, light: ScreenLight, mips: ProbeMips, env: EnvRotation, object_point_board_m: Point3<f64>, board_pose: BoardPose) -> ProbeFrames {
        let config = HeadlessConfig::new("compose", screen.width, screen.height).with_adapter(AdapterChoice::Default);
        let (gpu, cpu_reason) = match GpuComposer::open(&config, &screen, &setup).and_then(|mut g| g.set_probe(&mips).map(|_| g)) {
            Ok(g) => (Some(g), None),
            Err(e) => (None, Some(e.to_string())),
        };
        ProbeFrames { screen, setup, mips, env, object_point_board_m, board_pose, gpu, cpu_reason, view_masks: Vec::new(), gpu_mask: None, light }
    }

    /// Masks by view (`plan::directions::direction_masks`); each the projector's size.
    pub fn set_view_masks(&mut self, masks: Vec<(View, Vec<u8>)>) -> Result<(), String> {
        let n = (self.screen.width * self.screen.height) as usize;
        if let Some((v, m)) = masks.iter().find(|(_, m)| m.len() != n) {
            return Err(format!("the mask of the view at pan {:.3}°, tilt {:.3}° has {} pixels; the projector has {n}", v.pan_rad.to_degrees(), v.tilt_rad.to_degrees(), m.len()));
        }
        self.view_masks = masks;
        if let Some(gpu) = &mut self.gpu {
            gpu.set_mask(None).map_err(|e| e.to_string())?;
        }
        self.gpu_mask = None;
        Ok(())
    }

    pub fn on_gpu(&self) -> bool {
        self.gpu.is_some()
    }
}

impl ProbeFrames {
    fn frame_pose(&self, view: View) -> FramePose {
        let world_from_board = (self.board_pose)(view);
        FramePose::new(&world_from_board, self.object_point_board_m, &self.env.probe_from_board())
    }

    fn compose_levels(&mut self, levels: &[Option<i32>], view: View, width: u32, height: u32) -> Result<Arc<[f32]>, String> {
        if (width, height) != (self.screen.width, self.screen.height) {
            return Err(format!("the projector is {width} × {height}; the screen calibration is {} × {}", self.screen.width, self.screen.height));
        }
        if levels.len() != self.setup.regions.len() {
            return Err(format!("{} region levels for {} regions", levels.len(), self.setup.regions.len()));
        }
        if let Some(level) = levels.iter().flatten().find(|l| self.setup.range.index_of(**l).is_none()) {
            return Err(format!("probe level {level} is outside the levels {} ..= {}", self.setup.range.min, self.setup.range.max));
        }
        let pose = self.frame_pose(view);
        let mask = self.view_masks.iter().position(|(v, _)| *v == view);
        let rgb = match &mut self.gpu {
            Some(gpu) => {
                if mask != self.gpu_mask {
                    gpu.set_mask(mask.map(|i| &self.view_masks[i].1[..])).map_err(|e| e.to_string())?;
                    self.gpu_mask = mask;
                }
                gpu.compose_rgb(&pose, levels).map_err(|e| e.to_string())?
            }
            None => compose_frame(&self.screen, &self.setup, &pose, &self.mips, mask.map(|i| &self.view_masks[i].1[..]), levels).map_err(|e| e.to_string())?.rgb,
        };
        Ok(rgb.iter().map(|k| f32::from(*k) / 255.0).collect())
    }
}

impl PatternComposer for ProbeFrames {
    fn compose(&mut self, level: i32, view: View, width: u32, height: u32) -> Result<Arc<[f32]>, String> {
        let levels = vec![Some(level); self.setup.regions.len()];
        self.compose_levels(&levels, view, width, height)
    }

    fn compose_regions(&mut self, levels: &[Option<i32>], view: View, width: u32, height: u32) -> Result<Arc<[f32]>, String> {
        self.compose_levels(levels, view, width, height)
    }

    fn region_count(&self) -> usize {
        self.setup.regions.len()
    }

    fn level_light(&mut self, view: View) -> Result<LevelLight, String> {
        let world_from_board = (self.board_pose)(view);
        let normals: Vec<[f64; 3]> = REFERENCE_NORMALS_BOARD
            .iter()
            .map(|n| {
                let w = world_from_board.rotation * nalgebra::Vector3::from(*n);
                [w.x, w.y, w.z]
            })
            .collect();
        let pose = self.frame_pose(view);
        let mask = self.view_masks.iter().find(|(v, _)| *v == view).map(|(_, m)| &m[..]);
        level_light(&self.screen, &self.setup, &pose, &self.mips, mask, &self.light, LightSamples { normals_world: &normals, stride_px: LIGHT_STRIDE_PX }).map_err(|e| e.to_string())
    }
}

/// The probe of a plan as a lat-long probe: the built-in sky or the file, scaled.
pub fn plan_probe_mips(probe: &crate::plan::PlanProbe) -> Result<ProbeMips, String> {
    use vilcap_scene::probe::{default_sky_probe, load_probe, PrefilteredProbe};
    let mut latlong = if probe.source == crate::plan::probe::SKY_SOURCE {
        default_sky_probe(probe.latlong_width_px).map_err(|e| format!("the built-in sky: {e}"))?
    } else {
        let (latlong, report) = load_probe(std::path::Path::new(&probe.source), None, Some(probe.latlong_width_px)).map_err(|e| e.to_string())?;
        if !report.is_clean() {
            tracing::warn!("probe {}: {} texels were negative, NaN or infinite and are shown as 0", probe.source, report.bad_count());
        }
        latlong
    };
    for texel in latlong.rgb_mut() {
        for c in texel.iter_mut() {
            *c *= probe.scale as f32;
        }
    }
    Ok(ProbeMips::from_prefiltered(&PrefilteredProbe::new(&latlong)))
}

/// A compositor from a calibration set, for the RGB of camera `camera`: the screen's
/// 3-D points (and its flat field `G`, where calibrated), the projector's response, that
/// camera's mixing `M` and colour transform `C` (where calibrated), the region scale
/// `S` (calibrated, or the white scale the tables imply), and the pan/tilt kinematics
/// for the board's pose at each view. A capture composes from the rig's calibration
/// file; a twin dry run from the twin's true calibration, through this same function.
/// Composed over `regions` (one, or a multiplexed plan's grid), every region at the
/// one scale of the whole screen, so `H`'s coefficients are `10^L` in every region.
pub fn calibration_probe_frames(
    set: &vilcap_scene::calibration::CalibrationSet,
    camera: &str,
    probe: &crate::plan::PlanProbe,
    object_point_board_m: Point3<f64>,
    regions: RegionGrid,
) -> Result<ProbeFrames, String> {
    use vilcap_illumination::compose::white_region_scales;
    use vilcap_illumination::levels::LevelRange;
    use vilcap_scene::calibration::Channel;
    let ComposeTables { screen, response, mixing, colour, kinematics, region_scales } = compose_tables(set, camera).map_err(|e| e.to_string())?;
    let kinematics = kinematics.clone();
    let whole = ScreenPixels::from_calibration(screen, set.screen_flat_field.as_ref(), RegionGrid { columns: 1, rows: 1 }).map_err(|e| e.to_string())?;
    let scale = match region_scales {
        Some(s) => s[0],
        None => white_region_scales(&whole, mixing, response, colour).map_err(|e| e.to_string())?[0],
    };
    let pixels = if regions.count() == 1 { whole } else { ScreenPixels::from_calibration(screen, set.screen_flat_field.as_ref(), regions).map_err(|e| e.to_string())? };
    let scales = vec![scale; regions.count()];
    let span = [Channel::Red, Channel::Green, Channel::Blue].map(|c| {
        let t = response.table(c);
        (t[t.len() - 1] - t[0], t[0])
    });
    let m = &mixing.camera_from_projector;
    let light = ScreenLight {
        camera_from_showable: [0, 1, 2].map(|r| [0, 1, 2].map(|c| m[r][c] * span[c].0)),
        black_rgb: [0, 1, 2].map(|r| (0..3).map(|c| m[r][c] * span[c].1).sum()),
    };
    let range = LevelRange::new(probe.level_min, probe.level_max).map_err(|e| e.to_string())?;
    let setup = ComposeSetup::new(mixing, response, colour, &scales, range).map_err(|e| e.to_string())?;
    let [yaw, pitch, roll] = probe.rotation_deg;
    let env = EnvRotation::from_yaw_pitch_roll_deg(yaw, pitch, roll).map_err(|e| e.to_string())?;
    let mips = plan_probe_mips(probe)?;
    let board_pose: BoardPose = Box::new(move |v: View| kinematics.world_from_board(v.pan_rad, v.tilt_rad));
    Ok(ProbeFrames::new(pixels, setup, light, mips, env, object_point_board_m, board_pose))
}

/// What composing probe frames for one camera takes from a calibration set.
pub struct ComposeTables<'a> {
    pub screen: &'a vilcap_scene::calibration::ScreenGeometry,
    pub response: &'a vilcap_scene::calibration::ProjectorResponse,
    pub mixing: &'a vilcap_scene::calibration::Mixing,
    /// `C`, where calibrated.
    pub colour: Option<&'a vilcap_scene::calibration::ColourTransform>,
    pub kinematics: &'a vilcap_scene::calibration::PanTiltKinematics,
    /// The one region's calibrated scale, where calibrated.
    pub region_scales: Option<&'a [f64]>,
}

/// The tables of `set` that composing for `camera` needs (what `calibration_probe_frames`
/// reads; `vilcap capture` and `plan --capture` ask it before a run folder exists): the
/// screen, the projector response, the camera's mixing, the pan/tilt kinematics, and
/// region scales for one region if any; the first missing one is the error.
pub fn compose_tables<'a>(set: &'a vilcap_scene::calibration::CalibrationSet, camera: &str) -> Result<ComposeTables<'a>, vilcap_scene::calibration::CalibrationError> {
    let (screen, response, mixing, kinematics) = (set.require_screen()?, set.require_projector_response()?, set.require_mixing(camera)?, set.require_pan_tilt()?);
    let region_scales = match &set.region_scales {
        Some(s) if s.scales_counts_per_sec.len() != 1 => {
            return Err(vilcap_scene::calibration::CalibrationError::MissingTable {
                file: set.source.file.clone(),
                table: "region_scales".into(),
                hint: format!("it holds {} regions; probe frames are composed on one region", s.scales_counts_per_sec.len()),
            })
        }
        s => s.as_ref().map(|s| s.scales_counts_per_sec.as_slice()),
    };
    Ok(ComposeTables { screen, response, mixing, colour: set.camera(camera).and_then(|c| c.colour.as_ref()), kinematics, region_scales })
}

/// The twin's true calibration of a rig's `[world]` at the engine's projector
/// resolution, with the world's pan/tilt kinematics: what a perfect calibration of
/// that rig would hold.
pub fn twin_true_calibration(rig: &vilcap_scene::RigFile, world: &vilcap_scene::world::World) -> Result<(vilcap_scene::calibration::CalibrationSet, Point3<f64>), String> {
    use vilcap_twin::rig::{PreparedRig, TruthOptions};
    // The calibration needs the screen and the projector only: light paths the twin
    // cannot render (a plain-simulator run may have them) do not change it.
    let mut calibration_world = world.clone();
    let paths = &mut calibration_world.spec.light_paths;
    (paths.object_interreflection, paths.board_bounce, paths.room_bounce, paths.corner_interreflection) = (false, false, false, false);
    paths.path_depth = paths.path_depth.min(1);
    let rig_world = crate::twin_world::rig_world(rig, &calibration_world, 1).map_err(|e| e.to_string())?;
    let object_point_board_m = Point3::from(rig_world.object.as_ref().map_or([0.0; 3], |o| o.reference_point_board_m));
    let prepared = PreparedRig::new(rig_world).map_err(|e| e.to_string())?;
    // The twin cameras' counts per unit of the rig's relative radiance (twin
    // devices/camera.rs): so the truth's mixing, black and scales are in camera counts/s
    // as a measured calibration's are (composed drives do not depend on it; predicted
    // rates do).
    let physics = rig.simulation.clone().unwrap_or_else(vilcap_sim::default_physics);
    let counts_per_sec_per_radiance_rel = physics.white_signal_electrons_per_sec / physics.electrons_per_count;
    let mut truth = prepared
        .true_calibration(&TruthOptions { rig_name: rig.name.clone(), counts_per_sec_per_radiance_rel, ..Default::default() })
        .map_err(|e| e.to_string())?;
    truth.pan_tilt = Some(world.spec.pan_tilt.kinematics());
    Ok((truth, object_point_board_m))
}

/// A twin dry run's compositor: the twin's true calibration (`twin_true_calibration`)
/// for its first camera, composed for the world's object centre unless the probe names
/// a point.
pub fn twin_probe_frames(rig: &vilcap_scene::RigFile, world: &vilcap_scene::world::World, probe: &crate::plan::PlanProbe, regions: RegionGrid) -> Result<ProbeFrames, String> {
    let (truth, object_centre) = twin_true_calibration(rig, world)?;
    let camera = truth.cameras.first().map(|c| c.name.clone()).ok_or("the twin's truth has no camera")?;
    let object_point = probe.object_point_board_m.map_or(object_centre, Point3::from);
    calibration_probe_frames(&truth, &camera, probe, object_point, regions)
}

/// The region grid a plan composes over: its `[multiplex]` grid, or one region.
pub fn plan_regions(plan: &crate::plan::Plan) -> RegionGrid {
    plan.multiplex.as_ref().map_or(RegionGrid { columns: 1, rows: 1 }, |m| RegionGrid { columns: m.columns, rows: m.rows })
}

/// The calibration file `rig` names, in the folder the rig was loaded from, which must
/// hash as the plan recorded and match the rig.
pub fn plan_calibration(rig: &vilcap_scene::RigFile, rig_folder: Option<&std::path::Path>, plan: &crate::plan::Plan) -> Result<vilcap_scene::calibration::CalibrationSet, String> {
    use vilcap_scene::calibration::CalibrationSet;
    let folder = rig_folder.ok_or_else(|| format!("rig {}: it is embedded in the binary and has no calibration file", rig.name))?;
    let path = folder.join(&rig.calibration_file);
    let set = CalibrationSet::load(&path).map_err(|e| e.to_string())?;
    if set.source.file_sha256.as_ref() != Some(&plan.calibration_sha256) {
        return Err(format!("{}: it no longer hashes to {}, the calibration the run was planned with", path.display(), plan.calibration_sha256));
    }
    set.check_matches_rig(rig).map_err(|f| format!("{}: {f}", path.display()))?;
    Ok(set)
}

/// A capture's compositor: the plan's calibration (`plan_calibration`), for the plan's
/// first camera, composed for `[probe].object_point_board_m` (the board's origin when
/// absent).
pub fn capture_probe_frames(rig: &vilcap_scene::RigFile, rig_folder: Option<&std::path::Path>, plan: &crate::plan::Plan, probe: &crate::plan::PlanProbe) -> Result<ProbeFrames, String> {
    let set = plan_calibration(rig, rig_folder, plan).map_err(|e| format!("composing the probe: {e}"))?;
    let camera = plan.template.cameras.first().ok_or("the plan has no camera")?;
    let object_point = probe.object_point_board_m.map_or(Point3::origin(), Point3::from);
    calibration_probe_frames(&set, camera, probe, object_point, plan_regions(plan)).map_err(|e| format!("composing the probe: {e}"))
}

/// A capture's camera noise: `camera`'s photon transfer (and dark current) in `set`;
/// `None` where it holds no photon transfer.
pub fn capture_camera_noise(set: &vilcap_scene::calibration::CalibrationSet, camera: &str) -> Option<crate::engine::accumulate::CameraNoise> {
    let camera = set.camera(camera)?;
    let transfer = camera.photon_transfer.as_ref()?;
    let dark = camera.dark.as_ref().map_or(0.0, |d| d.dark_current_counts_per_sec * transfer.electrons_per_count);
    Some(crate::engine::accumulate::CameraNoise {
        electrons_per_count: transfer.electrons_per_count,
        read_noise_electrons: transfer.read_noise_electrons,
        full_well_electrons: transfer.full_well_electrons,
        dark_current_electrons_per_sec: dark.max(0.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::drivers_code::{TWIN_CALIBRATION, TWIN_RIG, TWIN_RIG_NAME};
    use crate::plan::PlanProbe;
    use vilcap_scene::calibration::CalibrationSet;

    const ONE: RegionGrid = RegionGrid { columns: 1, rows: 1 };

    fn sky(object_point_board_m: Option<[f64; 3]>) -> PlanProbe {
        PlanProbe { source: "sky".into(), rotation_deg: [10.0, 0.0, 0.0], scale: 1.0, level_min: -1, level_max: 1, latlong_width_px: 64, object_point_board_m }
    }

    /// A capture reads what a calibration step wrote: the twin's truth saved as a file
    /// and loaded again composes the twin's own frames, bit for bit.
    #[test]
    fn a_calibration_file_composes_what_the_twin_truth_composes() {
        let rig = vilcap_scene::LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap();
        let world = rig.world.as_ref().unwrap();
        let probe = sky(None);
        let mut twin = twin_probe_frames(&rig.rig, world, &probe, ONE).unwrap();
        let (truth, centre) = twin_true_calibration(&rig.rig, world).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let saved = truth.save(dir.path(), "calibration").unwrap();
        let loaded = CalibrationSet::load(&saved.toml_path).unwrap();
        let camera = loaded.cameras[0].name.clone();
        let mut from_file = calibration_probe_frames(&loaded, &camera, &probe, centre, ONE).unwrap();
        let view = View { pan_rad: 0.4, tilt_rad: 0.1 };
        let (w, h) = (rig.rig.projector.width_px, rig.rig.projector.height_px);
        for level in [-1, 0] {
            let a = twin.compose(level, view, w, h).unwrap();
            let b = from_file.compose(level, view, w, h).unwrap();
            assert!(a.iter().any(|v| *v > 0.0), "level {level} shows something");
            assert_eq!(a, b, "level {level}");
        }
        // The probe's object point is used: another point composes another frame.
        let mut moved = calibration_probe_frames(&loaded, &camera, &sky(Some([0.0, 0.0, 0.3])), Point3::new(0.0, 0.0, 0.3), ONE).unwrap();
        assert_ne!(moved.compose(0, view, w, h).unwrap(), twin.compose(0, view, w, h).unwrap());
    }

    /// A region grid composes what one region does when every region shows the level,
    /// and a frame with regions dark shows exactly the others' pixels.
    #[test]
    fn a_region_grid_composes_the_one_regions_frames_region_by_region() {
        let rig = vilcap_scene::LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap();
        let world = rig.world.as_ref().unwrap();
        let probe = sky(None);
        let mut one = twin_probe_frames(&rig.rig, world, &probe, ONE).unwrap();
        let mut grid = twin_probe_frames(&rig.rig, world, &probe, RegionGrid { columns: 2, rows: 2 }).unwrap();
        assert_eq!(grid.region_count(), 4);
        let (w, h) = (rig.rig.projector.width_px, rig.rig.projector.height_px);
        let view = View { pan_rad: 0.0, tilt_rad: 0.3 };
        for level in -1..=1 {
            let a = one.compose(level, view, w, h).unwrap();
            assert_eq!(grid.compose(level, view, w, h).unwrap(), a, "level {level}");
            let half = grid.compose_regions(&[Some(level), None, None, Some(level)], view, w, h).unwrap();
            for y in 0..h {
                for x in 0..w {
                    let i = (y * w + x) as usize;
                    let lit = (x < w / 2) == (y < h / 2);
                    let want = if lit { &a[3 * i..3 * i + 3] } else { &[0.0; 3][..] };
                    assert_eq!(&half[3 * i..3 * i + 3], want, "level {level} pixel ({x}, {y})");
                }
            }
        }
    }

    /// A capture's noise is its calibration's: photon transfer, and dark current in
    /// electrons; none without photon transfer.
    #[test]
    fn a_captures_camera_noise_comes_from_its_photon_transfer_and_dark_signal() {
        use vilcap_scene::calibration::{DarkModel, PhotonTransfer};
        let rig = vilcap_scene::LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap();
        let (mut set, _) = twin_true_calibration(&rig.rig, rig.world.as_ref().unwrap()).unwrap();
        let camera = set.cameras[0].name.clone();
        set.cameras[0].photon_transfer = None;
        assert_eq!(capture_camera_noise(&set, &camera), None);
        set.cameras[0].photon_transfer = Some(PhotonTransfer { format_version: 1, electrons_per_count: 1.5, read_noise_electrons: 4.0, full_well_electrons: 9000.0 });
        set.cameras[0].dark = Some(DarkModel { format_version: 1, bias_counts: 0.0, dark_current_counts_per_sec: 10.0, measured_exposures_secs: Vec::new(), measured_dark_counts: Vec::new() });
        let noise = capture_camera_noise(&set, &camera).unwrap();
        assert_eq!((noise.electrons_per_count, noise.read_noise_electrons, noise.full_well_electrons), (1.5, 4.0, 9000.0));
        assert!((noise.dark_current_electrons_per_sec - 15.0).abs() < 1e-12);
        assert_eq!(capture_camera_noise(&set, "nobody"), None);
    }

    #[test]
    fn a_calibration_without_kinematics_is_refused_naming_the_table() {
        let rig = vilcap_scene::LoadedRig::from_embedded(TWIN_RIG_NAME, TWIN_RIG, TWIN_CALIBRATION).unwrap();
        let (mut truth, centre) = twin_true_calibration(&rig.rig, rig.world.as_ref().unwrap()).unwrap();
        truth.pan_tilt = None;
        let camera = truth.cameras[0].name.clone();
        let Err(e) = calibration_probe_frames(&truth, &camera, &sky(None), centre, ONE) else { panic!("composed without kinematics") };
        assert!(e.contains("pan_tilt"), "{e}");
        let Err(e) = calibration_probe_frames(&truth, "nobody", &sky(None), centre, ONE) else { panic!("composed for a camera the set does not hold") };
        assert!(e.contains("nobody"), "{e}");
    }

    /// A plan's directions poses show their windows' masks: the planner's mask for each
    /// planned view (the plan's views bit for bit), and a masked frame is the unmasked
    /// one with the masked pixels dark.
    #[test]
    fn a_directions_pose_shows_its_window_s_mask() {
        use crate::plan::{compile, directions::direction_masks, CompileOptions, SequenceSource, Segment};
        let rig = vilcap_scene::LoadedRig::from_embedded(crate::embedded::SIM_RIG_NAME, crate::embedded::SIM_RIG, crate::embedded::SIM_CALIBRATION).unwrap();
        let world = rig.world.as_ref().unwrap();
        let text = include_str!("../sequences/directions.toml");
        let seq = SequenceSource { text: text.into(), source: "directions.toml".into(), folder: None };
        let plan = compile(&seq, &rig, &CompileOptions { dry_run: true, calibration_root: ".".into() }).unwrap();
        let masks = direction_masks(&plan, &rig.rig, world).unwrap();
        let views: Vec<View> = plan.segments.iter().flat_map(|s| match s { Segment::Fixed { poses } => poses.iter().map(|p| p.view).collect(), _ => vec![] }).collect();
        assert_eq!(masks.iter().map(|(v, _)| *v).collect::<Vec<_>>(), views);
        let (w, h) = (rig.rig.projector.width_px, rig.rig.projector.height_px);
        let probe = plan.probe.clone().unwrap();
        let mut plain = twin_probe_frames(&rig.rig, world, &probe, ONE).unwrap();
        let mut masked = twin_probe_frames(&rig.rig, world, &probe, ONE).unwrap();
        // One mask with a hole, so masking shows even where the window is whole.
        let mut with_hole = masks.clone();
        for (i, m) in with_hole[0].1.iter_mut().enumerate() {
            if (i as u32 % w) < w / 2 {
                *m = 0;
            }
        }
        masked.set_view_masks(with_hole.clone()).unwrap();
        let (view, mask) = &with_hole[0];
        let a = plain.compose(0, *view, w, h).unwrap();
        let b = masked.compose(0, *view, w, h).unwrap();
        let (mut dark, mut same) = (0usize, 0usize);
        for (i, m) in mask.iter().enumerate() {
            let (pa, pb) = (&a[3 * i..3 * i + 3], &b[3 * i..3 * i + 3]);
            if *m == 0 {
                assert_eq!(pb, &[0.0; 3], "masked pixel {i}");
                dark += usize::from(pa.iter().any(|v| *v > 0.0));
            } else {
                assert_eq!(pa, pb, "lit pixel {i}");
                same += usize::from(pa.iter().any(|v| *v > 0.0));
            }
        }
        assert!(dark > 1000 && same > 1000, "{dark} darkened, {same} kept");
        // Another view has no mask: it composes as the plain compositor does.
        let other = View { pan_rad: 0.123, tilt_rad: 0.0 };
        assert_eq!(masked.compose(0, other, w, h).unwrap(), plain.compose(0, other, w, h).unwrap());
        assert!(masked.set_view_masks(vec![(other, vec![1; 5])]).unwrap_err().contains("5 pixels"));
    }
}
