//! A dry run's pose images streamed into the SLF core: after each committed pose, each
//! camera's `H` is sampled at the mesh's vertices (`vilcap_slf::sampling`: the camera's
//! pinhole, visibility by a depth buffer, the pose result's validity mask), taken into
//! one partial SLF per camera position (`PositionedField` of `WlsField`s), and the SLF
//! file (docs/slf-format.md) in the run's `slf/` folder is rewritten, so a viewer sees
//! it grow.
//!
//! The geometry is what the capture would have, not the truth: the object's scan copy
//! (`[world.object.scan]`) in the board frame. The cameras and the pan/tilt unit's
//! kinematics are the twin's true calibration, as the dry run's compositor uses (until
//! calibrations are measured). A camera here is monochrome: `H` goes into all three
//! channels. A resumed run first takes in the poses its journal committed, from their
//! pose result files, in the order they were committed, so its SLF is the one an
//! uninterrupted run would have built.
//!
//! Each snapshot carries ψ per vertex (the file's quality atlas): the quality of the
//! summed SLF, each part of ψ the worst over the camera positions that took images
//! (`vilcap_slf::surface::file_quality`), from the same trackers that score an adaptive
//! segment's candidates.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Isometry3;
use vilcap_api::PanTiltPosition;
use vilcap_scene::calibration::PanTiltKinematics;
use vilcap_scene::rig::RigFile;
use vilcap_scene::world::World;
use vilcap_slf::format::write_snapshot_with_quality;
use vilcap_slf::sampling::{HdrImage, Intrinsics, PinholeCamera, RigidTransform, Sampler, SamplingConfig};
use vilcap_slf::surface::{file_quality, PointModelConfig, PositionedField, QualityConfig, QualityTracker, SurfaceGeometry, SurfaceLightField, WlsField};
use vilcap_slf::wls::{centres, Basis, Layout, PointFitConfig};

use crate::engine::{CommittedPose, PoseSink};
use crate::plan::View;
use crate::records::{read_exr_channels, read_journal, Document, EventData, RunDir};

/// Where in a run folder the SLF lives.
pub const SLF_DIR: &str = "slf";

/// The centre layout of the streamed SLF (the one `vilcap bench slf` judges).
pub fn stream_layout() -> Layout {
    Layout::ConcentricDisk { rings: 4 }
}

struct StreamCamera {
    name: String,
    intrinsics: Intrinsics,
    camera_from_world: Isometry3<f64>,
}

/// What the stream knows of the rig: the mesh, the unit's kinematics, the cameras.
pub struct SlfRig {
    pub geometry: SurfaceGeometry,
    kinematics: PanTiltKinematics,
    cameras: Vec<StreamCamera>,
}

impl SlfRig {
    /// The twin's, for `rig`'s resolved `world` (see the module's text).
    pub fn for_twin(rig: &RigFile, world: &World) -> Result<SlfRig, String> {
        let mesh = world.scan_mesh().map_err(|e| format!("the object's scan copy: {e}"))?;
        let normals = mesh.normals.clone().unwrap_or_else(|| mesh.vertex_normals_area_weighted());
        let geometry = SurfaceGeometry::new(mesh.positions_m.clone(), &normals, mesh.triangles.clone()).map_err(|e| format!("the object's scan copy: {e}"))?;
        let rig_world = crate::twin_world::rig_world(rig, world, 1).map_err(|e| e.to_string())?;
        let cameras = rig_world
            .cameras
            .iter()
            .map(|c| {
                let k = &c.pinhole;
                StreamCamera {
                    name: c.name.clone(),
                    // The twin's pinhole has pixel centres at integers, as the sampler.
                    intrinsics: Intrinsics { fx: k.fx_px, fy: k.fy_px, cx: k.cx_px, cy: k.cy_px, width: k.width_px as usize, height: k.height_px as usize },
                    camera_from_world: k.world_from_camera.inverse(),
                }
            })
            .collect();
        Ok(SlfRig { geometry, kinematics: world.spec.pan_tilt.kinematics(), cameras })
    }

    fn camera(&self, name: &str) -> Result<(usize, &StreamCamera), String> {
        self.cameras.iter().enumerate().find(|(_, c)| c.name == name).ok_or_else(|| format!("camera {name} is not in the rig's world"))
    }

    fn camera_from_board(&self, camera: &StreamCamera, pan_tilt: PanTiltPosition) -> Isometry3<f64> {
        camera.camera_from_world * self.kinematics.world_from_board(pan_tilt.pan_rad, pan_tilt.tilt_rad)
    }

    /// Camera `name` at `pan_tilt` as the sampler takes it (intrinsics and
    /// `camera_from_object`, the object being in the board frame).
    pub fn pinhole(&self, name: &str, pan_tilt: PanTiltPosition) -> Result<PinholeCamera, String> {
        let (_, c) = self.camera(name)?;
        Ok(PinholeCamera { intrinsics: c.intrinsics, camera_from_object: rigid(&self.camera_from_board(c, pan_tilt)) })
    }

    /// Camera `name` as it saw the object at `pan_tilt`, in the board frame (to render
    /// the SLF from where an image was taken).
    pub fn board_camera(&self, name: &str, pan_tilt: PanTiltPosition) -> Result<vilcap_twin::geometry::Camera, String> {
        let (_, c) = self.camera(name)?;
        let k = &c.intrinsics;
        let board_from_camera = self.camera_from_board(c, pan_tilt).inverse();
        vilcap_twin::geometry::Camera::new(k.width as u32, k.height as u32, k.fx, k.fy, k.cx, k.cy, board_from_camera).map_err(|e| e.to_string())
    }
}

pub struct SlfStream {
    folder: PathBuf,
    rig: SlfRig,
    sampler: Sampler,
    field: PositionedField<WlsField>,
    /// The quality heuristic ψ per camera position (its partial SLF's).
    quality: BTreeMap<String, QualityTracker>,
}

impl SlfStream {
    /// The stream of a dry run on the twin of `rig`'s resolved `world`, writing into
    /// `run`'s `slf/`; the poses `run` has already committed are taken in first.
    pub fn for_twin(rig: &RigFile, world: &World, run: &RunDir) -> Result<SlfStream, String> {
        let slf_rig = SlfRig::for_twin(rig, world)?;
        let layout = stream_layout();
        let config = PointModelConfig::Centres(PointFitConfig { basis: Basis::Linear, support: 2.0 * layout.spacing(), centres: centres(layout).map_err(|e| e.to_string())? });
        let g = slf_rig.geometry.clone();
        let field = PositionedField::new(move || WlsField::new(g.clone(), config.clone()));
        let sampler = Sampler::new(SamplingConfig::default()).map_err(|e| e.to_string())?;
        let mut stream = SlfStream { folder: run.abs(SLF_DIR), rig: slf_rig, sampler, field, quality: BTreeMap::new() };
        stream.take_in_committed(run)?;
        Ok(stream)
    }

    pub fn folder(&self) -> &Path {
        &self.folder
    }

    /// The poses `run`'s journal committed, from their pose result files.
    fn take_in_committed(&mut self, run: &RunDir) -> Result<(), String> {
        if !run.journal_path().exists() {
            return Ok(());
        }
        let contents = read_journal(&run.journal_path()).map_err(|e| e.to_string())?;
        let docs = contents.committed();
        let mut results: Vec<(usize, String, String)> = Vec::new();
        let mut any = false;
        for doc in docs {
            match doc {
                Document::Event(e) => {
                    if let EventData::PoseResult { camera, file, .. } = &e.data {
                        results.push((e.pose_index, camera.clone(), file.clone()));
                    }
                }
                Document::Checkpoint(c) => {
                    for (pose_index, camera, file) in results.drain(..).filter(|r| r.0 == c.pose_index) {
                        let image = read_exr_channels(&run.abs(&file)).map_err(|e| e.to_string())?;
                        let channel = |name: &str| image.channel(name).map(|c| c.to_vec()).ok_or_else(|| format!("{file}: no channel {name}"));
                        let (value, valid, variance) = (channel("H")?, channel("valid")?, channel("variance")?);
                        self.add(&CommittedPose { pose_index, camera: &camera, pan_tilt: c.pan_tilt, width: image.width, height: image.height, value: &value, valid: &valid, variance: &variance }, false)?;
                        any = true;
                    }
                }
                _ => {}
            }
        }
        if any {
            self.write()?;
        }
        Ok(())
    }

    fn add(&mut self, pose: &CommittedPose, write: bool) -> Result<(), String> {
        let (index, _) = self.rig.camera(pose.camera)?;
        let pinhole = self.rig.pinhole(pose.camera, pose.pan_tilt)?;
        let cameras = self.rig.cameras.len();
        let rgb: Vec<[f32; 3]> = pose.value.iter().map(|v| [*v; 3]).collect();
        let valid: Vec<bool> = pose.valid.iter().map(|v| *v > 0.5).collect();
        let image = HdrImage { width: pose.width as usize, height: pose.height as usize, rgb: &rgb, valid: &valid, variance: Some(pose.variance) };
        let stats = self.sampler.sample(&self.rig.geometry, &pinhole, &image).map_err(|e| e.to_string())?;
        tracing::debug!("pose {} {}: {} of {} vertices seen ({} occluded, {} back-facing, {} outside, {} on invalid pixels)", pose.pose_index, pose.camera, stats.seen, stats.vertices, stats.occluded, stats.back_facing, stats.outside, stats.invalid_pixels);
        let view = self.sampler.view(pose.pose_index * cameras + index);
        if !self.quality.contains_key(pose.camera) {
            let tracker = QualityTracker::new(self.rig.geometry.clone(), QualityConfig::default()).map_err(|e| e.to_string())?;
            self.quality.insert(pose.camera.to_string(), tracker);
        }
        let tracker = self.quality.get_mut(pose.camera).expect("inserted above");
        // Scored against the partial SLF as it was before this image.
        let mut part = self.field.part_mut(pose.camera);
        tracker.observe(&view, |v| part.as_mut().and_then(|f| f.radiance(v, view.eye_m))).map_err(|e| e.to_string())?;
        self.field.incorporate(pose.camera, &view).map_err(|e| e.to_string())?;
        if write {
            self.write()?;
        }
        Ok(())
    }

    fn write(&mut self) -> Result<(), String> {
        let Some(snapshot) = self.field.snapshot().map_err(|e| e.to_string())? else { return Ok(()) };
        // One tracker per camera position with a part (the map is ordered by name).
        let quality = file_quality(self.quality.values());
        write_snapshot_with_quality(&self.folder, &snapshot, quality.as_ref()).map_err(|e| e.to_string())?;
        Ok(())
    }
}

fn rigid(iso: &Isometry3<f64>) -> RigidTransform {
    let r = iso.rotation.to_rotation_matrix();
    let m = r.matrix();
    RigidTransform { rotation: std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])), translation_m: [iso.translation.x, iso.translation.y, iso.translation.z] }
}

impl PoseSink for SlfStream {
    fn committed(&mut self, pose: &CommittedPose) -> Result<(), String> {
        self.add(pose, true)
    }

    /// Per candidate, ψ summed over what each camera would see from its pose; a camera
    /// position with no image yet sees ψ = its unsampled maximum.
    fn view_scores(&mut self, candidates: &[View]) -> Option<Vec<f64>> {
        // A camera position with no image yet scores as an unsampled field does.
        let unsampled = QualityTracker::new(self.rig.geometry.clone(), QualityConfig::default()).ok()?;
        let mut scores = Vec::with_capacity(candidates.len());
        for view in candidates {
            let pan_tilt = PanTiltPosition { pan_rad: view.pan_rad, tilt_rad: view.tilt_rad };
            let mut score = 0.0;
            for camera in &self.rig.cameras {
                let pinhole = self.rig.pinhole(&camera.name, pan_tilt).ok()?;
                let eye = pinhole.eye_m();
                score += match self.quality.get(&camera.name) {
                    Some(q) => q.view_score(eye),
                    None => unsampled.view_score(eye),
                };
            }
            scores.push(score);
        }
        Some(scores)
    }
}
