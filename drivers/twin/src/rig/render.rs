//! The camera render: per camera pixel, the mean radiance over the pixel (linear camera
//! RGB, relative units). Each pixel is split into s × s strata; a stratum's centre (or a
//! seeded jittered point in it) is traced: the object and board are shaded by the
//! near-field sum (shade.rs), the screen shows L_s of the projector pixel there,
//! occluders and the room are black, and the mirror sphere is integrated over its
//! reflected footprint (mirror.rs) on a finer grid of cells.
//!
//! Frames of one pose share everything geometric: `PoseCache` holds, per pixel, its
//! shading points and mirror maps, and (by default) the transport cache of
//! transport.rs: per shading point a fixed, visibility-tested cut of the screen's
//! geometry tree with its kernels, so a frame costs one pass of node moments up the
//! tree and one multiply-add chain per cached node. A sparse frame (at most
//! `exact_walk_max_lit_pixels` lit pixels) takes the per-frame Barnes–Hut walk
//! instead: it costs one root-to-leaf walk per lit pixel and keeps the lit pixels'
//! own positions, where the cached cut would put a lone pixel at its node's first
//! order.
//! Rows are split over threads; every pixel is computed alone and records are merged in
//! row order, so the result does not depend on the thread count.
//!
//! Optical PSF (optional, Gaussian σ px): the object/board/screen image is convolved
//! with the pixel-integrated Gaussian; the mirror's cells are splatted from their
//! sub-pixel light positions with the Gaussian integrated over each pixel box, so a
//! spot far smaller than a pixel keeps its sub-pixel centroid.

use std::ops::Deref;
use std::sync::Arc;

use nalgebra::Isometry3;

use super::board_bounce::BoardBounce;
use super::emitters::EmitterTree;
use super::error::{invalid, RigError};
use super::mirror::{integrate, mirror_term, MirrorTerm};
use super::prepared::PreparedRig;
use super::radiance::ScreenRadiance;
use super::scene::{PoseScene, PrimaryHit, ShadePoint};
use super::shade::{shade_fast, shade_reference};
use super::transport::{CutParams, NodeMoments, Transport};
use super::vecm::{gauss_mass, mix64, unit_from};
use crate::geometry::Camera;

/// Options of the fast render.
#[derive(Debug, Clone, PartialEq)]
pub struct RigRenderOptions {
    /// s: s × s strata per pixel for object, board and screen.
    pub samples_per_axis: u32,
    /// Jitter each stratum's point (seeded) instead of its centre.
    pub jitter: bool,
    /// Cells per pixel axis on the mirror sphere.
    pub mirror_cells_per_axis: u32,
    /// Barnes–Hut opening angle θ (node radius / distance) for smooth transport.
    pub opening_angle_rad: f64,
    /// Inside a GGX lobe the opening angle is this fraction of α (if smaller than θ).
    pub lobe_opening_fraction: f64,
    pub psf_sigma_px: Option<f64>,
    /// 0: all available cores.
    pub threads: usize,
    pub seed: u64,
    /// Precompute the transport cache in `prepare_pose` (transport.rs); off: every
    /// frame walks its own emitter tree (θ above).
    pub transport_cache: bool,
    /// Opening angle of the cached cut. Its nodes carry a first-order correction, so
    /// they may be larger than the walk's for the same error.
    pub cut_opening_angle_rad: f64,
    /// The cached cut's opening angle inside a GGX lobe, as a fraction of α.
    pub cut_lobe_opening_fraction: f64,
    /// The cached cut's opening angle where a node's cone passes near an analytic
    /// occluder (camera bodies) or its bounding sphere straddles the horizon is at most
    /// this, then halved (the children's-centroid visibility test and the horizon
    /// clamp are only as good as the node is small). Independent of
    /// `cut_opening_angle_rad`, so a coarse cut keeps shadow edges and the terminator.
    pub cut_edge_opening_rad: f64,
    /// Frames with at most this many lit projector pixels take the per-frame walk.
    pub exact_walk_max_lit_pixels: usize,
    /// Object self-occlusion in the cached cut is tested per node below this angular
    /// radius only where a larger node's centroid and children's centroids did not all
    /// clear the object (transport.rs); 0 tests every node.
    pub object_visibility_rad: f64,
    /// With a room (`LightPaths::room`): `n × n` directions per shading point for the
    /// share of its hemisphere that sees the room (room.rs).
    pub room_samples_per_axis: u32,
    /// With the board's bounce (`LightPaths::board_bounce`): cells along the board's
    /// longer side (board_bounce.rs).
    pub board_cells_per_axis: u32,
}

impl Default for RigRenderOptions {
    fn default() -> Self {
        RigRenderOptions {
            samples_per_axis: 1,
            jitter: false,
            mirror_cells_per_axis: 4,
            opening_angle_rad: 0.04,
            lobe_opening_fraction: 0.16,
            psf_sigma_px: None,
            threads: 0,
            seed: 1,
            transport_cache: true,
            // The lit-region case of the reference check broke at θ ≥ 0.06 (0.56 σ)
            // only through nodes near the camera bodies' shadows and at the horizon,
            // whose size was tied to θ; with those capped by `cut_edge_opening_rad`
            // it is 0.20 σ at θ = 0.08 (and 0.1), lobe 0.25 (0.36 σ at lobe 0.32).
            cut_opening_angle_rad: 0.08,
            cut_lobe_opening_fraction: 0.25,
            cut_edge_opening_rad: 0.04,
            exact_walk_max_lit_pixels: 256,
            object_visibility_rad: 0.3,
            room_samples_per_axis: 16,
            board_cells_per_axis: 12,
        }
    }
}

impl RigRenderOptions {
    /// A coarse preset for dry runs on small cameras (e.g. 160 × 120): larger nodes in
    /// the cached cut and in the walk, two mirror cells per axis. Its error against the
    /// reference is reported by `checks::render_vs_reference_check`, not bounded.
    pub fn dry_run() -> RigRenderOptions {
        RigRenderOptions {
            mirror_cells_per_axis: 2,
            opening_angle_rad: 0.1,
            lobe_opening_fraction: 0.3,
            cut_opening_angle_rad: 0.25,
            cut_lobe_opening_fraction: 0.6,
            // Edges as coarse as the rest (0.04 here: lit region 8.5 σ → 0.6 σ, but
            // 5× the cut entries and 3× the setup).
            cut_edge_opening_rad: 0.25,
            ..RigRenderOptions::default()
        }
    }
}

/// How surface points are shaded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShadeMode {
    /// The transport cache for dense frames, the per-frame walk for sparse ones (or
    /// always the walk when the cache is off).
    Fast,
    /// Always the per-frame Barnes–Hut walk (opening_angle_rad).
    TreeWalk,
    /// Every lit pixel with s × s sub-samples over its footprint.
    Reference { emitter_sub_samples: u32 },
}

/// A rendered camera image.
#[derive(Debug, Clone, PartialEq)]
pub struct RigImage {
    pub width_px: u32,
    pub height_px: u32,
    pub radiance_rel: Vec<[f64; 3]>,
    /// Pixels whose centre sees the object.
    pub object_mask: Vec<bool>,
}

#[derive(Debug, Clone, Copy)]
enum Term {
    /// Index into the pose's shading points.
    Shade(u32),
    Screen(Option<u32>),
    Mirror(MirrorTerm, [f64; 2]),
    /// The room seen past the rig.
    Room,
}

/// The rig a pose cache renders with: borrowed, or shared so the cache can outlive
/// the caller's borrow (the twin's camera keeps one per pose across frames).
enum RigRef<'a> {
    Borrowed(&'a PreparedRig),
    Shared(Arc<PreparedRig>),
}

impl Deref for RigRef<'_> {
    type Target = PreparedRig;
    fn deref(&self) -> &PreparedRig {
        match self {
            RigRef::Borrowed(r) => r,
            RigRef::Shared(r) => r,
        }
    }
}

/// Everything of one (camera, pose) that no frame changes.
pub struct PoseCache<'a> {
    rig: RigRef<'a>,
    world_from_board: Isometry3<f64>,
    camera: Camera,
    options: RigRenderOptions,
    /// Per row: (pixel column, weight, term).
    rows: Vec<Vec<(u32, f64, Term)>>,
    object_mask: Vec<bool>,
    shade_points: Vec<ShadePoint>,
    transport: Option<Transport>,
    /// Per shading point R(x), with a room (room.rs).
    room_kernels: Option<Vec<[f32; 3]>>,
    /// The board's cells and each point's weights toward them (board_bounce.rs).
    board_bounce: Option<BoardBounce>,
    setup_ms: f64,
}

/// A pose cache that owns its rig (`PreparedRig::prepare_pose_owned`).
pub type OwnedPoseCache = PoseCache<'static>;

/// What a pose cache holds and what building it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseCacheStats {
    pub shading_points: usize,
    /// Cached cut entries (inner nodes + leaves) over all shading points.
    pub transport_entries: usize,
    pub mean_nodes_per_point: f64,
    /// Shadow rays traced to build the cuts.
    pub setup_shadow_rays: u64,
    /// The transport cache's bytes (entries and ranges).
    pub transport_bytes: usize,
    /// Everything else of the cache (per-pixel terms, shading points, mask).
    pub other_bytes: usize,
    pub setup_ms: f64,
}

pub(crate) fn thread_count(t: usize) -> usize {
    if t > 0 {
        t
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

/// `f(row)` for every row, rows interleaved over threads, results in row order.
pub(crate) fn par_rows<T: Send>(rows: u32, threads: usize, f: impl Fn(u32) -> T + Sync) -> Vec<T> {
    let n = thread_count(threads).min(rows.max(1) as usize);
    let mut out: Vec<Option<T>> = (0..rows).map(|_| None).collect();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|t| {
                let f = &f;
                s.spawn(move || (t as u32..rows).step_by(n).map(|r| (r, f(r))).collect::<Vec<_>>())
            })
            .collect();
        for h in handles {
            // A panicking worker is a bug in this module; re-raise it on the caller.
            for (r, v) in h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)) {
                out[r as usize] = Some(v);
            }
        }
    });
    out.into_iter().map(|v| v.expect("every row computed")).collect()
}

/// `f(row, row_slice)` over the rows (length `row_len`) of `out`, in contiguous blocks
/// of rows per thread. Each row is written by one thread only.
pub(crate) fn par_chunks<T: Send>(out: &mut [T], row_len: usize, threads: usize, f: impl Fn(usize, &mut [T]) + Sync) {
    if out.is_empty() || row_len == 0 {
        return;
    }
    let rows = out.len().div_ceil(row_len);
    let n = thread_count(threads).min(rows);
    if n <= 1 || out.len() < 4096 {
        for (y, r) in out.chunks_mut(row_len).enumerate() {
            f(y, r);
        }
        return;
    }
    let per = rows.div_ceil(n);
    std::thread::scope(|s| {
        for (b, block) in out.chunks_mut(per * row_len).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (i, r) in block.chunks_mut(row_len).enumerate() {
                    f(b * per + i, r);
                }
            });
        }
    });
}

/// `par_chunks` with one record per row: `f(row, row_slice, record)`.
pub(crate) fn par_chunks_with<T: Send, R: Send>(out: &mut [T], row_len: usize, records: &mut [R], threads: usize, f: impl Fn(usize, &mut [T], &mut R) + Sync) {
    if out.is_empty() || row_len == 0 {
        return;
    }
    let rows = out.len().div_ceil(row_len);
    assert_eq!(records.len(), rows, "one record per row");
    let n = thread_count(threads).min(rows);
    if n <= 1 || out.len() < 4096 {
        for (y, (r, rec)) in out.chunks_mut(row_len).zip(records.iter_mut()).enumerate() {
            f(y, r, rec);
        }
        return;
    }
    let per = rows.div_ceil(n);
    std::thread::scope(|s| {
        for (b, (block, recs)) in out.chunks_mut(per * row_len).zip(records.chunks_mut(per)).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (i, (r, rec)) in block.chunks_mut(row_len).zip(recs.iter_mut()).enumerate() {
                    f(b * per + i, r, rec);
                }
            });
        }
    });
}

/// Reusable large scratch buffers of a per-frame computation: a fresh allocation of a
/// few MB costs more in page faults than the arithmetic that fills it. `take` gives a
/// buffer of the asked length whose contents are unspecified (the caller overwrites
/// every element); `put` gives it back (a few are kept).
#[derive(Debug, Default)]
pub(crate) struct Scratch<T>(std::sync::Mutex<Vec<Vec<T>>>);

impl<T: Copy + Default> Scratch<T> {
    pub(crate) fn take(&self, len: usize) -> Vec<T> {
        let mut v = self.0.lock().unwrap_or_else(|e| e.into_inner()).pop().unwrap_or_default();
        v.resize(len, T::default());
        v
    }

    pub(crate) fn put(&self, v: Vec<T>) {
        let mut pool = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if pool.len() < 4 {
            pool.push(v);
        }
    }
}

fn check_options(o: &RigRenderOptions) -> Result<(), RigError> {
    if o.samples_per_axis == 0 || o.samples_per_axis > 64 {
        return Err(invalid("samples_per_axis", o.samples_per_axis, "must be in 1..=64"));
    }
    if o.mirror_cells_per_axis == 0 || o.mirror_cells_per_axis > 64 {
        return Err(invalid("mirror_cells_per_axis", o.mirror_cells_per_axis, "must be in 1..=64"));
    }
    if !(o.opening_angle_rad >= 0.0 && o.opening_angle_rad < 1.0) {
        return Err(invalid("opening_angle_rad", o.opening_angle_rad, "must be in [0, 1)"));
    }
    if !(o.lobe_opening_fraction > 0.0 && o.lobe_opening_fraction < 1.0) {
        return Err(invalid("lobe_opening_fraction", o.lobe_opening_fraction, "must be in (0, 1)"));
    }
    if !(o.cut_opening_angle_rad >= 0.0 && o.cut_opening_angle_rad < 1.0) {
        return Err(invalid("cut_opening_angle_rad", o.cut_opening_angle_rad, "must be in [0, 1)"));
    }
    if !(o.object_visibility_rad >= 0.0 && o.object_visibility_rad < 2.0) {
        return Err(invalid("object_visibility_rad", o.object_visibility_rad, "must be in [0, 2)"));
    }
    if !(o.cut_edge_opening_rad > 0.0 && o.cut_edge_opening_rad < 1.0) {
        return Err(invalid("cut_edge_opening_rad", o.cut_edge_opening_rad, "must be in (0, 1)"));
    }
    if !(o.cut_lobe_opening_fraction > 0.0 && o.cut_lobe_opening_fraction < 1.0) {
        return Err(invalid("cut_lobe_opening_fraction", o.cut_lobe_opening_fraction, "must be in (0, 1)"));
    }
    if o.board_cells_per_axis == 0 || o.board_cells_per_axis > 256 {
        return Err(invalid("board_cells_per_axis", o.board_cells_per_axis, "must be in 1..=256"));
    }
    if o.room_samples_per_axis == 0 || o.room_samples_per_axis > 64 {
        return Err(invalid("room_samples_per_axis", o.room_samples_per_axis, "must be in 1..=64"));
    }
    if let Some(s) = o.psf_sigma_px {
        if !(s > 0.0 && s <= 50.0) {
            return Err(invalid("psf_sigma_px", s, "must be in (0, 50]"));
        }
    }
    Ok(())
}

impl PreparedRig {
    pub(crate) fn pose_scene(&self, world_from_board: &Isometry3<f64>) -> PoseScene<'_> {
        let size = self.world.object.as_ref().and_then(|o| o.mesh.bounding_box()).map_or(1.0, |b| b.diagonal_m());
        let boxes = self.world.occluders();
        let mut occluder_spheres: Vec<([f64; 3], f64)> = boxes.iter().map(|b| (super::vecm::point(&b.world_from_box, [0.0; 3]), super::vecm::norm(b.half_extents_m))).collect();
        if let Some(s) = &self.world.mirror_sphere {
            occluder_spheres.push((s.centre_m, s.radius_m));
        }
        if let Some(b) = &self.world.board {
            let c = super::vecm::point(&(world_from_board * b.board_from_plane), [0.0; 3]);
            occluder_spheres.push((c, (b.half_width_m.powi(2) + b.half_height_m.powi(2)).sqrt()));
        }
        PoseScene { world: &self.world, bvh: self.bvh.as_ref(), world_from_board: *world_from_board, boxes, self_hit_m: 1e-9 * size, occluder_spheres }
    }

    /// The frame-independent part of rendering camera `camera` at `world_from_board`.
    pub fn prepare_pose(&self, camera: usize, world_from_board: &Isometry3<f64>, options: &RigRenderOptions) -> Result<PoseCache<'_>, RigError> {
        build_pose_cache(RigRef::Borrowed(self), camera, world_from_board, options)
    }

    /// `prepare_pose` for a shared rig: the cache holds the `Arc`, so it borrows nothing.
    pub fn prepare_pose_owned(self: &Arc<Self>, camera: usize, world_from_board: &Isometry3<f64>, options: &RigRenderOptions) -> Result<OwnedPoseCache, RigError> {
        build_pose_cache(RigRef::Shared(self.clone()), camera, world_from_board, options)
    }

    fn pose_terms(&self, camera: usize, world_from_board: &Isometry3<f64>, options: &RigRenderOptions) -> Result<PoseTerms, RigError> {
        check_options(options)?;
        if !world_from_board.to_homogeneous().iter().all(|v| v.is_finite()) {
            return Err(invalid("world_from_board", "non-finite", "pose must be finite"));
        }
        let cam = self.world.cameras.get(camera).ok_or_else(|| invalid("camera", camera, format!("the rig has {} cameras", self.world.cameras.len())))?.pinhole.clone();
        let scene = self.pose_scene(world_from_board);
        let (s, mc) = (options.samples_per_axis, options.mirror_cells_per_axis);
        let room_on = self.world.light_paths.room.is_some();
        let built = par_rows(cam.height_px, options.threads, |y| {
            let mut terms = Vec::new();
            let mut points = Vec::new();
            let mut mask = Vec::with_capacity(cam.width_px as usize);
            for x in 0..cam.width_px {
                let centre_hit = cam.ray_through_pixel(x as f64, y as f64).map(|r| scene.primary(r.origin_m, r.dir));
                mask.push(matches!(centre_hit, Ok(PrimaryHit::Object(_))));
                for j in 0..s {
                    for i in 0..s {
                        let (jx, jy) = if options.jitter {
                            let h = mix64(options.seed ^ mix64(((y as u64) << 32 | x as u64) ^ mix64((j * s + i) as u64)));
                            (unit_from(h), unit_from(mix64(h)))
                        } else {
                            (0.5, 0.5)
                        };
                        let px = x as f64 - 0.5 + (i as f64 + jx) / s as f64;
                        let py = y as f64 - 0.5 + (j as f64 + jy) / s as f64;
                        let Ok(ray) = cam.ray_through_pixel(px, py) else { continue };
                        let w = 1.0 / (s * s) as f64;
                        match scene.primary(ray.origin_m, ray.dir) {
                            PrimaryHit::Object(sp) | PrimaryHit::Board(sp) => {
                                // Row-local index; made global when the rows are merged.
                                terms.push((x, w, Term::Shade(points.len() as u32)));
                                points.push(sp);
                            }
                            PrimaryHit::Screen { point_m, panel } => terms.push((x, w, Term::Screen(self.screen_pixel(point_m, panel)))),
                            PrimaryHit::Room if room_on => terms.push((x, w, Term::Room)),
                            // Mirror strata are replaced by the finer mirror cells below.
                            PrimaryHit::Sphere { .. } | PrimaryHit::Dark | PrimaryHit::Room => {}
                        }
                    }
                }
                if self.world.mirror_sphere.is_some() {
                    for j in 0..mc {
                        for i in 0..mc {
                            let x0 = x as f64 - 0.5 + i as f64 / mc as f64;
                            let y0 = y as f64 - 0.5 + j as f64 / mc as f64;
                            let (x1, y1) = (x0 + 1.0 / mc as f64, y0 + 1.0 / mc as f64);
                            let c = [0.5 * (x0 + x1), 0.5 * (y0 + y1)];
                            let Ok(ray) = cam.ray_through_pixel(c[0], c[1]) else { continue };
                            if let PrimaryHit::Sphere { point_m, normal, dir } = scene.primary(ray.origin_m, ray.dir) {
                                let term = mirror_term(&scene, &cam, [x0, y0, x1, y1], &self.footprints, (&point_m, &normal, &dir));
                                terms.push((x, 1.0 / (mc * mc) as f64, Term::Mirror(term, c)));
                            }
                        }
                    }
                }
            }
            (terms, mask, points)
        });
        let mut rows = Vec::with_capacity(built.len());
        let mut object_mask = Vec::with_capacity((cam.width_px * cam.height_px) as usize);
        let mut shade_points = Vec::new();
        for (mut t, m, p) in built {
            let base = shade_points.len() as u32;
            for term in &mut t {
                if let Term::Shade(i) = &mut term.2 {
                    *i += base;
                }
            }
            rows.push(t);
            object_mask.extend(m);
            shade_points.extend(p);
        }
        // The board's cells are shaded with the rest (their light is the bounce's source).
        let bounce_board = self.world.board.as_ref().filter(|_| self.world.light_paths.board_bounce);
        let first_cell = shade_points.len();
        let cell_corners: Vec<[[f64; 3]; 4]> = match bounce_board {
            Some(b) => super::board_bounce::board_cells(b, world_from_board, options.board_cells_per_axis)
                .into_iter()
                .map(|(corners, sp)| {
                    shade_points.push(sp);
                    corners
                })
                .collect(),
            None => Vec::new(),
        };
        let transport = options.transport_cache.then(|| {
            let params = CutParams { theta_rad: options.cut_opening_angle_rad, edge_theta_rad: options.cut_edge_opening_rad, lobe_fraction: options.cut_lobe_opening_fraction, object_visibility_rad: options.object_visibility_rad };
            Transport::build(self, &scene, &shade_points, params, options.threads)
        });
        let room_kernels = room_on.then(|| {
            // Each point's light under a unit-radiance screen: the lit screen's exact share.
            let unit = ScreenRadiance::intended(self.footprints.clone(), vec![[1.0; 3]; self.footprints.pixels.len()]);
            let lit_screen: Vec<[f64; 3]> = match (&transport, unit) {
                (Some(t), Ok(unit)) => {
                    let moments = NodeMoments::build(self.geometry_tree(), &unit, options.threads);
                    (0..shade_points.len()).map(|k| t.shade(k, &moments, &unit)).collect()
                }
                (None, Ok(unit)) => {
                    let tree = EmitterTree::build(&unit);
                    shade_points.iter().map(|sp| shade_fast(&scene, &tree, sp, options.opening_angle_rad, options.lobe_opening_fraction)).collect()
                }
                (_, Err(_)) => vec![[0.0; 3]; shade_points.len()],
            };
            let lit = |panel: usize, at: [f64; 3]| self.screen_pixel(at, panel).is_some();
            super::room::room_kernels(&scene, &shade_points, &lit_screen, &lit, options.room_samples_per_axis, options.threads)
        });
        let board_bounce = bounce_board.map(|b| BoardBounce::build(&scene, b, &shade_points, first_cell, &cell_corners, options.threads));
        Ok(PoseTerms { camera: cam, rows, object_mask, shade_points, transport, room_kernels, board_bounce })
    }

    /// The projector pixel whose footprint a screen point lies in.
    fn screen_pixel(&self, point_m: [f64; 3], panel: usize) -> Option<u32> {
        let uv = self.world.projector.pinhole.project(point_m)?;
        let (x, y) = (uv[0].round(), uv[1].round());
        let (w, h) = (self.footprints.width_px, self.footprints.height_px);
        if !(x >= 0.0 && y >= 0.0 && x < w as f64 && y < h as f64) {
            return None;
        }
        let (x, y) = (x as u32, y as u32);
        self.footprints.at(x, y).filter(|f| f.panel as usize == panel).map(|_| y * w + x)
    }

    /// Fast render of one frame (prepare_pose + render_frame).
    pub fn render(&self, camera: usize, world_from_board: &Isometry3<f64>, screen: &ScreenRadiance, options: &RigRenderOptions) -> Result<RigImage, RigError> {
        self.prepare_pose(camera, world_from_board, options)?.render_frame(screen)
    }

    /// The reference: same camera samples (`options`), brute-force near-field sums.
    pub fn render_reference(&self, camera: usize, world_from_board: &Isometry3<f64>, screen: &ScreenRadiance, options: &RigRenderOptions, emitter_sub_samples: u32) -> Result<RigImage, RigError> {
        if emitter_sub_samples == 0 || emitter_sub_samples > 32 {
            return Err(invalid("emitter_sub_samples", emitter_sub_samples, "must be in 1..=32"));
        }
        self.prepare_pose(camera, world_from_board, options)?.render_with(screen, ShadeMode::Reference { emitter_sub_samples })
    }
}

struct PoseTerms {
    camera: Camera,
    rows: Vec<Vec<(u32, f64, Term)>>,
    object_mask: Vec<bool>,
    shade_points: Vec<ShadePoint>,
    transport: Option<Transport>,
    room_kernels: Option<Vec<[f32; 3]>>,
    board_bounce: Option<BoardBounce>,
}

fn build_pose_cache<'a>(rig: RigRef<'a>, camera: usize, world_from_board: &Isometry3<f64>, options: &RigRenderOptions) -> Result<PoseCache<'a>, RigError> {
    let t0 = std::time::Instant::now();
    let terms = rig.pose_terms(camera, world_from_board, options)?;
    let PoseTerms { camera, rows, object_mask, shade_points, transport, room_kernels, board_bounce } = terms;
    let setup_ms = t0.elapsed().as_secs_f64() * 1e3;
    Ok(PoseCache { rig, world_from_board: *world_from_board, camera, options: options.clone(), rows, object_mask, shade_points, transport, room_kernels, board_bounce, setup_ms })
}

impl PoseCache<'_> {
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    pub fn shading_point_count(&self) -> usize {
        self.shade_points.len()
    }

    /// Sizes and setup cost of this cache.
    pub fn stats(&self) -> PoseCacheStats {
        let entries = self.transport.as_ref().map_or(0, |t| t.entries());
        let terms: usize = self.rows.iter().map(|r| r.capacity() * std::mem::size_of::<(u32, f64, Term)>()).sum();
        PoseCacheStats {
            shading_points: self.shade_points.len(),
            transport_entries: entries,
            mean_nodes_per_point: entries as f64 / self.shade_points.len().max(1) as f64,
            setup_shadow_rays: self.transport.as_ref().map_or(0, |t| t.rays),
            transport_bytes: self.transport.as_ref().map_or(0, |t| t.memory_bytes()),
            other_bytes: terms + self.shade_points.len() * std::mem::size_of::<ShadePoint>() + self.object_mask.len(),
            setup_ms: self.setup_ms,
        }
    }

    /// Whether `render_frame` shades `screen` from the transport cache (dense frames)
    /// rather than by the per-frame walk (sparse frames, or no cache).
    pub fn uses_transport(&self, screen: &ScreenRadiance) -> bool {
        self.transport.is_some() && screen.radiance_rel.iter().filter(|l| super::vecm::weight(**l) > 0.0).take(self.options.exact_walk_max_lit_pixels + 1).count() > self.options.exact_walk_max_lit_pixels
    }

    pub fn render_frame(&self, screen: &ScreenRadiance) -> Result<RigImage, RigError> {
        self.render_with(screen, ShadeMode::Fast)
    }

    pub fn render_with(&self, screen: &ScreenRadiance, mode: ShadeMode) -> Result<RigImage, RigError> {
        let fp = &self.rig.footprints;
        if (screen.width_px(), screen.height_px()) != (fp.width_px, fp.height_px) || screen.radiance_rel.len() != fp.pixels.len() {
            return Err(RigError::Size { what: "screen radiance", got_w: screen.width_px(), got_h: screen.height_px(), want_w: fp.width_px, want_h: fp.height_px });
        }
        // Only whether the frame has more than the sparse limit of lit pixels matters.
        let lit = screen.radiance_rel.iter().filter(|l| super::vecm::weight(**l) > 0.0).take(self.options.exact_walk_max_lit_pixels + 1).count();
        let cached = match (mode, &self.transport) {
            (ShadeMode::Fast, Some(t)) if lit > self.options.exact_walk_max_lit_pixels => Some(t),
            _ => None,
        };
        let moments = cached.map(|_| NodeMoments::build(self.rig.geometry_tree(), screen, self.options.threads));
        let walk = matches!(mode, ShadeMode::TreeWalk) || (matches!(mode, ShadeMode::Fast) && cached.is_none());
        let tree = (walk && lit > 0).then(|| EmitterTree::build(screen));
        let scene = self.rig.pose_scene(&self.world_from_board);
        let (w, h) = (self.camera.width_px, self.camera.height_px);
        let psf = self.options.psf_sigma_px;
        let (theta, lobe) = (self.options.opening_angle_rad, self.options.lobe_opening_fraction);
        let room = super::room::room_radiance(&self.rig.world.light_paths, screen);
        // A shading point's light from the screen and the room, by the frame's mode.
        let shade_point = |k: usize| -> [f64; 3] {
            let sp = &self.shade_points[k];
            let l = match (cached, &moments, &tree, mode) {
                (Some(t), Some(m), _, _) => t.shade(k, m, screen),
                (_, _, Some(t), _) => shade_fast(&scene, t, sp, theta, lobe),
                (_, _, None, ShadeMode::Reference { emitter_sub_samples }) => shade_reference(&scene, screen, sp, emitter_sub_samples),
                _ => [0.0; 3],
            };
            let r = self.room_kernels.as_ref().map_or([0.0; 3], |kernels| kernels[k].map(f64::from));
            [0, 1, 2].map(|c| l[c] + r[c] * room[c])
        };
        // The board's cells this frame: the bounce's source.
        let cell_radiance: Vec<[f64; 3]> = self.board_bounce.as_ref().map_or_else(Vec::new, |b| (b.first_cell..b.first_cell + b.cells).map(shade_point).collect());
        let rows = par_rows(h, self.options.threads, |y| {
            let mut row = vec![[0.0; 3]; w as usize];
            let mut records: Vec<([f64; 2], [f64; 3])> = Vec::new();
            for (x, weight, term) in &self.rows[y as usize] {
                let px = &mut row[*x as usize];
                match term {
                    Term::Shade(k) => {
                        let l = shade_point(*k as usize);
                        let b = self.board_bounce.as_ref().map_or([0.0; 3], |b| b.at(*k as usize, &cell_radiance));
                        for c in 0..3 {
                            px[c] += weight * (l[c] + b[c]);
                        }
                    }
                    Term::Room => {
                        for c in 0..3 {
                            px[c] += weight * room[c];
                        }
                    }
                    Term::Screen(Some(i)) => {
                        let l = screen.radiance_rel[*i as usize];
                        for c in 0..3 {
                            px[c] += weight * l[c];
                        }
                    }
                    Term::Screen(None) => {}
                    Term::Mirror(m, centre) => {
                        let (v, at) = integrate(m, screen, room);
                        let v = v.map(|c| c * weight);
                        if psf.is_some() {
                            records.push((at.unwrap_or(*centre), v));
                        } else {
                            for c in 0..3 {
                                px[c] += v[c];
                            }
                        }
                    }
                }
            }
            (row, records)
        });
        if let Some(m) = moments {
            self.rig.geometry_tree().scratch.put(m.values);
        }
        let mut image: Vec<[f64; 3]> = Vec::with_capacity((w * h) as usize);
        let mut records = Vec::new();
        for (r, rec) in rows {
            image.extend(r);
            records.extend(rec);
        }
        if let Some(sigma) = psf {
            image = convolve(&image, w, h, sigma);
            for (at, v) in records {
                splat(&mut image, w, h, at, v, sigma);
            }
        }
        Ok(RigImage { width_px: w, height_px: h, radiance_rel: image, object_mask: self.object_mask.clone() })
    }
}

fn psf_radius(sigma: f64) -> i64 {
    (4.0 * sigma).ceil() as i64 + 1
}

/// Separable convolution with the pixel-integrated Gaussian (zero outside the image).
fn convolve(image: &[[f64; 3]], w: u32, h: u32, sigma: f64) -> Vec<[f64; 3]> {
    let r = psf_radius(sigma);
    let k: Vec<f64> = (-r..=r).map(|i| gauss_mass(i as f64 - 0.5, i as f64 + 0.5, sigma)).collect();
    let ks: f64 = k.iter().sum();
    let k: Vec<f64> = k.iter().map(|v| v / ks).collect();
    let (w, h) = (w as i64, h as i64);
    let pass = |src: &[[f64; 3]], horizontal: bool| {
        let mut out = vec![[0.0; 3]; src.len()];
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0; 3];
                for (t, kv) in k.iter().enumerate() {
                    let o = t as i64 - r;
                    let (xx, yy) = if horizontal { (x + o, y) } else { (x, y + o) };
                    if xx >= 0 && xx < w && yy >= 0 && yy < h {
                        let v = src[(yy * w + xx) as usize];
                        for c in 0..3 {
                            acc[c] += kv * v[c];
                        }
                    }
                }
                out[(y * w + x) as usize] = acc;
            }
        }
        out
    };
    pass(&pass(image, true), false)
}

/// Adds `v` spread by the Gaussian centred at `at`, integrated over each pixel box.
fn splat(image: &mut [[f64; 3]], w: u32, h: u32, at: [f64; 2], v: [f64; 3], sigma: f64) {
    let r = psf_radius(sigma);
    let (cx, cy) = (at[0].round() as i64, at[1].round() as i64);
    let wx: Vec<f64> = (cx - r..=cx + r).map(|i| gauss_mass(i as f64 - 0.5 - at[0], i as f64 + 0.5 - at[0], sigma)).collect();
    let wy: Vec<f64> = (cy - r..=cy + r).map(|j| gauss_mass(j as f64 - 0.5 - at[1], j as f64 + 0.5 - at[1], sigma)).collect();
    let norm = wx.iter().sum::<f64>() * wy.iter().sum::<f64>();
    for (a, j) in (cy - r..=cy + r).enumerate() {
        for (b, i) in (cx - r..=cx + r).enumerate() {
            if i >= 0 && j >= 0 && i < w as i64 && j < h as i64 {
                let k = wx[b] * wy[a] / norm;
                let px = &mut image[(j * w as i64 + i) as usize];
                for c in 0..3 {
                    px[c] += k * v[c];
                }
            }
        }
    }
}

#[cfg(test)]
impl PoseCache<'_> {
    /// Test access: the shading point a camera pixel's first stratum shades, with the
    /// transport cache and the pose's scene.
    pub(crate) fn debug_point(&self, x: u32, y: u32) -> Option<(usize, &ShadePoint)> {
        self.rows[y as usize].iter().find_map(|(px, _, t)| match t {
            Term::Shade(k) if *px == x => Some((*k as usize, &self.shade_points[*k as usize])),
            _ => None,
        })
    }
    pub(crate) fn debug_transport(&self) -> Option<&Transport> {
        self.transport.as_ref()
    }
}
