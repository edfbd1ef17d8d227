//! The SLF core's held-out figures: both representations trained on the twin's
//! ground-truth renders at the training views and judged at held-out views, each at
//! least `MIN_HELDOUT_SEPARATION_RAD` from every training view. A vertex is trained on
//! only in the views where the twin's visibility says the camera sees it. The error is
//!
//! ```text
//! error = √Σ(ŷ − y)² / √Σy²      (linear HDR)
//! ```
//!
//! over the object pixels of each held-out view, a pixel's prediction being its
//! triangle's corners' predictions blended by the hit's barycentric weights (what a
//! renderer of a vertex field draws). A pixel none of whose corners the field has data
//! for counts with ŷ = 0 (and is reported). The renders are deterministic (no Monte
//! Carlo noise floor under these errors). Beside the
//! judged figures: the seed's Table 4.1 (held-out error per WLS centre layout, mean and
//! standard deviation over the held-out views) and its Figure 4.10 (error against
//! image count for hierarchical, adaptive and batch construction).

use crate::bench::figure::{Bound, Figure, Kind};
use crate::bench::slf_data::{eye_for, hemisphere_views, render_views, ViewData};
use vilcap_scene::mesh::builtin::default_object;
use vilcap_scene::probe::LatLongProbe;
use vilcap_slf::surface::{PointModelConfig, SlfError, SurfaceGeometry, SurfaceLightField, SvdField, SvdFieldConfig, VertexView, WlsField};
use vilcap_slf::wls::{centres, AdaptiveConfig, Basis, Layout, PointFitConfig};

pub const HELDOUT_VIEWS: usize = 20;
pub const MIN_HELDOUT_SEPARATION_RAD: f64 = 0.0872664626; // 5°
/// Image counts of the error-against-images figures.
pub const IMAGE_COUNTS: [usize; 4] = [10, 20, 40, 80];

/// `count` held-out directions: spirals at other phases, keeping those at least the
/// separation from every training view, spread by taking every k-th.
pub fn heldout_views(training: &[[f64; 3]], count: usize, min_elevation_rad: f64) -> Result<Vec<[f64; 3]>, String> {
    let min_cos = MIN_HELDOUT_SEPARATION_RAD.cos();
    let mut candidates = Vec::new();
    for phase in [1.3, 2.1, 2.9, 0.7] {
        for d in hemisphere_views(4 * count, min_elevation_rad, phase) {
            if training.iter().all(|t| t[0] * d[0] + t[1] * d[1] + t[2] * d[2] < min_cos) {
                candidates.push(d);
            }
        }
        if candidates.len() >= 2 * count {
            break;
        }
    }
    if candidates.len() < count {
        return Err(format!("only {} held-out directions lie 5° from every training view; {count} needed", candidates.len()));
    }
    let step = candidates.len() as f64 / count as f64;
    Ok((0..count).map(|k| candidates[(k as f64 * step) as usize]).collect())
}

pub fn geometry() -> Result<SurfaceGeometry, String> {
    let mesh = default_object();
    let normals = mesh.normals.clone().ok_or("the built-in object has no normals")?;
    SurfaceGeometry::new(mesh.positions_m.clone(), &normals, mesh.triangles.clone()).map_err(|e| e.to_string())
}

/// The view's samples in the core's form.
fn vertex_samples(data: &ViewData, view: usize) -> (Vec<[f64; 3]>, Vec<bool>) {
    let n = data.vertex_count;
    let radiance = (0..n).map(|v| [0, 1, 2].map(|c| data.radiance[(3 * v + c, view)])).collect();
    let seen = (0..n).map(|v| data.seen[(3 * v, view)]).collect();
    (radiance, seen)
}

pub fn train(field: &mut dyn SurfaceLightField, data: &ViewData, directions: &[[f64; 3]], order: &[usize]) -> Result<(), SlfError> {
    for &j in order {
        let (radiance, seen) = vertex_samples(data, j);
        field.incorporate(&VertexView { image: j, eye_m: eye_for(directions[j]), radiance: &radiance, seen: &seen })?;
    }
    field.finish()
}

#[derive(Debug, Clone, Copy, Default)]
pub struct HeldoutError {
    pub rel_error: f64,
    /// Mean and standard deviation of the per-view relative errors.
    pub per_view_mean: f64,
    pub per_view_std: f64,
    pub pixels: usize,
    /// Object pixels none of whose triangle's corners the field could predict.
    pub missing: usize,
}

/// Over the object pixels of every view: each pixel's prediction is its triangle's
/// corners' predictions blended by the hit's barycentric weights (as a renderer draws a
/// vertex field), renormalised over the corners the field has data for.
pub fn heldout_error(field: &mut dyn SurfaceLightField, data: &ViewData, directions: &[[f64; 3]]) -> HeldoutError {
    let (mut e2, mut y2) = (0.0, 0.0);
    let mut out = HeldoutError::default();
    let mut per_view = Vec::new();
    let mut cache: Vec<Option<Option<[f64; 3]>>> = vec![None; data.vertex_count];
    for (j, d) in directions.iter().enumerate() {
        let eye = eye_for(*d);
        cache.iter_mut().for_each(|c| *c = None);
        let (mut ve2, mut vy2) = (0.0, 0.0);
        for px in &data.pixels[j] {
            out.pixels += 1;
            let (mut yhat, mut wsum) = ([0.0; 3], 0.0);
            for (v, b) in px.corners.iter().zip(px.barycentric) {
                let slot = &mut cache[*v as usize];
                let predicted = *slot.get_or_insert_with(|| field.radiance(*v as usize, eye));
                if let Some(p) = predicted {
                    for c in 0..3 {
                        yhat[c] += b * p[c];
                    }
                    wsum += b;
                }
            }
            if wsum > 0.0 {
                yhat = yhat.map(|x| x / wsum);
            } else {
                out.missing += 1;
            }
            for (yh, y) in yhat.iter().zip(px.rgb) {
                ve2 += (yh - y).powi(2);
                vy2 += y * y;
            }
        }
        e2 += ve2;
        y2 += vy2;
        if vy2 > 0.0 {
            per_view.push((ve2 / vy2).sqrt());
        }
    }
    out.rel_error = (e2 / y2).sqrt();
    let n = per_view.len().max(1) as f64;
    out.per_view_mean = per_view.iter().sum::<f64>() / n;
    out.per_view_std = (per_view.iter().map(|e| (e - out.per_view_mean).powi(2)).sum::<f64>() / n).sqrt();
    out
}

/// The WLS configuration the held-out figure is judged with.
pub fn wls_config(layout: Layout) -> Result<PointModelConfig, String> {
    Ok(PointModelConfig::Centres(PointFitConfig { basis: Basis::Linear, support: 2.0 * layout.spacing(), centres: centres(layout).map_err(|e| e.to_string())? }))
}

pub const JUDGED_LAYOUT: Layout = Layout::ConcentricDisk { rings: 4 };

/// The trees of the error-against-images figure: the same depth, refined everywhere
/// (hierarchical) or where the fit misses (adaptive).
fn tree(adaptive: bool) -> PointModelConfig {
    PointModelConfig::Quadtree(AdaptiveConfig {
        basis: Basis::Linear,
        max_depth: 3,
        support_over_half_diagonal: 1.5,
        split_tolerance_rel: adaptive.then_some(0.02),
        min_samples: 6,
    })
}

/// The finest tree level as fixed centres, fitted with every sample at once: the
/// reference with global knowledge (seed §4.5.1).
fn batch() -> Result<PointModelConfig, String> {
    let layout = Layout::Grid { per_diameter: 8 };
    Ok(PointModelConfig::Centres(PointFitConfig { basis: Basis::Linear, support: 1.5 * layout.spacing() * std::f64::consts::FRAC_1_SQRT_2 * 2.0, centres: centres(layout).map_err(|e| e.to_string())? }))
}

/// Everything at one roughness: the judged errors (and optionally the tables).
pub fn figures_at(alpha: f64, probe: &LatLongProbe, training: &[[f64; 3]], train_data: &ViewData, tables: bool, size_px: u32, min_elevation_rad: f64) -> Result<Vec<Figure>, String> {
    let suffix = if alpha == 0.3 { String::new() } else { format!("_alpha{}", format!("{alpha}").replace('.', "p")) };
    let heldout = heldout_views(training, HELDOUT_VIEWS, min_elevation_rad)?;
    let test = render_views(&heldout, size_px, alpha, probe)?;
    let order: Vec<usize> = (0..training.len()).collect();
    let a = Kind::Accuracy;
    let judged = || if alpha == 0.3 { Bound::AtMost(0.05) } else { Bound::Reported };
    let mut out = Vec::new();

    let mut wls = WlsField::new(geometry()?, wls_config(JUDGED_LAYOUT)?).map_err(|e| e.to_string())?;
    train(&mut wls, train_data, training, &order).map_err(|e| e.to_string())?;
    let e = heldout_error(&mut wls, &test, &heldout);
    out.push(Figure::new(&format!("heldout_rel_error_wls{suffix}"), e.rel_error, "ratio", judged(), a));
    out.push(Figure::new(&format!("heldout_missing_pixels_wls{suffix}"), e.missing as f64, "pixels", Bound::Reported, a));

    let mut svd = SvdField::new(geometry()?, SvdFieldConfig::default()).map_err(|e| e.to_string())?;
    train(&mut svd, train_data, training, &order).map_err(|e| e.to_string())?;
    let e = heldout_error(&mut svd, &test, &heldout);
    out.push(Figure::new(&format!("heldout_rel_error_svd{suffix}"), e.rel_error, "ratio", judged(), a));
    out.push(Figure::new(&format!("heldout_missing_pixels_svd{suffix}"), e.missing as f64, "pixels", Bound::Reported, a));
    if alpha == 0.3 {
        out.push(Figure::new("heldout_pixels", e.pixels as f64, "pixels", Bound::Reported, a));
        out.push(Figure::new("svd_patches", svd.patch_count() as f64, "patches", Bound::Reported, a));
    }
    if !tables {
        return Ok(out);
    }
    // Table 4.1.
    for layout in [Layout::Grid { per_diameter: 8 }, Layout::ConcentricDisk { rings: 4 }, Layout::JitteredGrid { per_diameter: 8, seed: 41 }, Layout::JitteredConcentricDisk { rings: 4, seed: 41 }] {
        let mut f = WlsField::new(geometry()?, wls_config(layout)?).map_err(|e| e.to_string())?;
        train(&mut f, train_data, training, &order).map_err(|e| e.to_string())?;
        let e = heldout_error(&mut f, &test, &heldout);
        out.push(Figure::new(&format!("wls_layout_{}_rel_error_mean", layout.name()), e.per_view_mean, "ratio", Bound::Reported, a));
        out.push(Figure::new(&format!("wls_layout_{}_rel_error_std", layout.name()), e.per_view_std, "ratio", Bound::Reported, a));
    }
    // Figure 4.10: the first n images of one shuffled order.
    let shuffled: Vec<usize> = (0..training.len()).map(|k| (k * 37) % training.len()).collect();
    for n in IMAGE_COUNTS.iter().copied().filter(|n| *n <= training.len()) {
        for (name, config) in [("hierarchical", tree(false)), ("adaptive", tree(true)), ("batch", batch()?)] {
            let mut f = WlsField::new(geometry()?, config).map_err(|e| e.to_string())?;
            train(&mut f, train_data, training, &shuffled[..n]).map_err(|e| e.to_string())?;
            let e = heldout_error(&mut f, &test, &heldout);
            out.push(Figure::new(&format!("wls_error_vs_images_{name}_{n}"), e.rel_error, "ratio", Bound::Reported, a));
        }
    }
    Ok(out)
}
