//! Checks of `[world]` that need only the text: each value on its own (finite, not
//! negative where physical, fractions ≤ 1), the either/or choices, the mixing matrix,
//! and the camera names against `[[cameras]]`. Geometry that needs the object's mesh
//! is checked by `World::resolve` (geometry_checks.rs).

use super::board::TAG36H11_COUNT;
use super::checker::{Checked, Checker};
use super::object::BuiltinObject;
use super::WorldSpec;
use crate::calibration::{condition_number, MAX_CONDITION_NUMBER};
use crate::input_error::{InputError, InputErrorKind as K};
use crate::material::Material;
use crate::rig::RigFile;
use nalgebra::Matrix3;

const PASSIVE: &str = "a passive surface reflects at most the light it receives";

/// Check every value of `world` (a part of `rig`, parsed from `text`).
pub fn check_values(world: &WorldSpec, rig: &RigFile, text: &str, source: &str) -> Result<(), InputError> {
    let c = Checker { text, source };
    c.non_negative("world", "lamp_drift_fraction_per_hour", &[world.lamp_drift_fraction_per_hour])?;
    c.non_negative("world", "lamp_warmup_secs", &[world.lamp_warmup_secs])?;
    if !(world.lamp_warmup_start_fraction > 0.0 && world.lamp_warmup_start_fraction <= 1.0) {
        return Err(c.err(K::InvalidValue, "world", "lamp_warmup_start_fraction", format!("{} is not in (0, 1]", world.lamp_warmup_start_fraction)));
    }
    colour_matrix(&c, "world", "camera_from_probe_rel", &world.camera_from_probe_rel, "a probe colour would look negative to the camera", "the colour transform")?;
    screen(&c, world)?;
    projector(&c, world)?;
    cameras(&c, world, rig)?;
    pan_tilt(&c, world)?;
    board(&c, world)?;
    object(&c, world)?;
    sphere(&c, world)?;
    if world.light_paths.path_depth == 0 {
        return Err(c.err(K::InvalidValue, "world.light_paths", "path_depth", "0 renders nothing; 1 is direct lighting only"));
    }
    room(&c, world)?;
    match (&world.witness, &rig.sync) {
        (Some(w), _) => c.positive("world.witness", "card_radiance_rel", &[w.card_radiance_rel])?,
        (None, Some(_)) => {
            return Err(c.err(K::MissingKey, "sync", "code_bits", "a twin rig with [sync] needs [world.witness]: the card the frame code lights"))
        }
        (None, None) => {}
    }
    Ok(())
}

/// Largest room reflectance: an enclosure whose walls keep more than 95 % of the light
/// is an integrating sphere, not a lab.
const MAX_ROOM_REFLECTANCE: f64 = 0.95;
/// Smallest room: it encloses a rig of a metre-sized screen.
const MIN_ROOM_AREA_M2: f64 = 6.0;

fn room(c: &Checker, w: &WorldSpec) -> Checked {
    let t = "world.light_paths";
    let lp = &w.light_paths;
    c.finite(t, "room_reflectance_fraction", &[lp.room_reflectance_fraction])?;
    if !(0.0..=MAX_ROOM_REFLECTANCE).contains(&lp.room_reflectance_fraction) {
        return Err(c.err(K::InvalidValue, t, "room_reflectance_fraction", format!("{} is not in [0, {MAX_ROOM_REFLECTANCE}]", lp.room_reflectance_fraction)));
    }
    c.finite(t, "room_area_m2", &[lp.room_area_m2])?;
    if !(lp.room_area_m2 >= MIN_ROOM_AREA_M2) {
        return Err(c.err(K::InvalidValue, t, "room_area_m2", format!("{} m² is smaller than a room around a rig ({MIN_ROOM_AREA_M2} m²)", lp.room_area_m2)));
    }
    Ok(())
}

fn screen(c: &Checker, w: &WorldSpec) -> Checked {
    let t = "world.screen";
    let s = &w.screen;
    if s.shape != "plane" && s.shape != "corner" {
        return Err(c.err(K::InvalidValue, t, "shape", format!("`{}` is not a screen shape; expected plane or corner", s.shape)));
    }
    if s.brdf != "lambertian" {
        return Err(c.err(K::InvalidValue, t, "brdf", format!("`{}` is not a screen BRDF; expected lambertian", s.brdf)));
    }
    c.positive(t, "width_m", &[s.width_m])?;
    c.positive(t, "height_m", &[s.height_m])?;
    c.finite(t, "corner_angle_deg", &[s.corner_angle_deg])?;
    if !(s.corner_angle_deg > 0.0 && s.corner_angle_deg < 180.0) {
        return Err(c.err(K::InvalidValue, t, "corner_angle_deg", format!("{}° is not in (0°, 180°)", s.corner_angle_deg)));
    }
    c.finite(t, "centre_m", &s.centre_m)?;
    c.direction(t, "normal", s.normal)?;
    c.direction(t, "up", s.up)?;
    if s.rotation().is_none() {
        return Err(c.err(K::Contradiction, t, "up", "`up` is parallel to `normal`; it must say which way is up on the screen"));
    }
    c.fraction(t, "reflectance_fraction", &s.reflectance_fraction, PASSIVE)?;
    c.fraction(t, "texture_amplitude_fraction", &[s.texture_amplitude_fraction], "the reflectance would go negative")?;
    c.positive(t, "texture_scale_m", &[s.texture_scale_m])?;
    c.non_negative(t, "spreading_width_m", &[s.spreading_width_m])
}

fn projector(c: &Checker, w: &WorldSpec) -> Checked {
    let t = "world.projector";
    let p = &w.projector;
    c.finite(t, "position_m", &p.position_m)?;
    match (p.forward, p.rotation_xyz_deg) {
        (Some(_), Some(_)) => {
            return Err(c.err(K::Contradiction, t, "rotation_xyz_deg", "give `forward` (with `up`) or `rotation_xyz_deg`, not both"))
        }
        (None, None) => return Err(c.err(K::MissingKey, t, "forward", "the projector needs `forward` (with `up`) or `rotation_xyz_deg`")),
        (Some(f), None) => {
            c.direction(t, "forward", f)?;
            c.direction(t, "up", p.up)?;
            if p.rotation().is_none() {
                return Err(c.err(K::Contradiction, t, "up", "`up` is parallel to `forward`; it must fix the projector's roll"));
            }
        }
        (None, Some(r)) => c.finite(t, "rotation_xyz_deg", &r)?,
    }
    let pinhole = p.fx_px.is_some() || p.fy_px.is_some();
    match (pinhole, p.throw_ratio_rel) {
        (true, Some(_)) => return Err(c.err(K::Contradiction, t, "throw_ratio_rel", "give fx_px and fy_px or throw_ratio_rel, not both")),
        (false, None) => return Err(c.err(K::MissingKey, t, "fx_px", "the projector needs fx_px and fy_px, or throw_ratio_rel")),
        (true, None) => {
            for (key, v) in [("fx_px", p.fx_px), ("fy_px", p.fy_px)] {
                let Some(v) = v else {
                    return Err(c.err(K::MissingKey, t, key, "give both fx_px and fy_px"));
                };
                c.positive(t, key, &[v])?;
            }
        }
        (false, Some(r)) => c.positive(t, "throw_ratio_rel", &[r])?,
    }
    for (key, v) in [("cx_px", p.cx_px), ("cy_px", p.cy_px)] {
        c.finite(t, key, &v.into_iter().collect::<Vec<_>>())?;
    }
    c.positive(t, "response_gamma_rel", &[p.response_gamma_rel])?;
    c.fraction(t, "response_knee_fraction", &[p.response_knee_fraction], "the knee is a drive value in [0, 1]")?;
    colour_matrix(c, t, "mixing_rel", &p.mixing_rel, "a primary adds light to a channel, never removes it", "the mixing matrix")?;
    c.fraction(t, "black_level_fraction", &[p.black_level_fraction], "a black frame is not brighter than a white one")?;
    c.fraction(t, "flare_fraction", &[p.flare_fraction], "flare is a share of the frame's own light")?;
    body_box(c, t, p.body_box_min_m, p.body_box_max_m)
}

/// `M` and `C` are inverted on the way to the projector: refuse a singular one (and
/// negative entries, `why_not_negative` says what they would mean). Diagonal is allowed.
fn colour_matrix(c: &Checker, t: &str, key: &str, rows: &[[f64; 3]; 3], why_not_negative: &str, what: &str) -> Checked {
    for (r, row) in rows.iter().enumerate() {
        for (col, &v) in row.iter().enumerate() {
            if !v.is_finite() || v < 0.0 {
                let why = if v.is_finite() { format!("is negative; {why_not_negative}") } else { "is not a finite number".to_string() };
                return Err(c.err(K::InvalidValue, t, key, format!("row {r}, column {col}: {v} {why}")));
            }
        }
    }
    let cond = condition_number(&Matrix3::from_fn(|r, col| rows[r][col]));
    if cond.is_nan() || cond > MAX_CONDITION_NUMBER {
        return Err(c.err(
            K::InvalidValue,
            t,
            key,
            format!("{what} is singular or nearly so (condition number {cond:e} > {MAX_CONDITION_NUMBER:e}); the projector's drives need its inverse"),
        ));
    }
    Ok(())
}

fn body_box(c: &Checker, t: &str, min: [f64; 3], max: [f64; 3]) -> Checked {
    c.finite(t, "body_box_min_m", &min)?;
    c.finite(t, "body_box_max_m", &max)?;
    if (0..3).any(|k| min[k] > max[k]) {
        return Err(c.err(K::Contradiction, t, "body_box_min_m", format!("{min:?} is not below body_box_max_m {max:?} in every axis")));
    }
    Ok(())
}

fn cameras(c: &Checker, w: &WorldSpec, rig: &RigFile) -> Checked {
    for name in w.cameras.keys() {
        if rig.camera(name).is_none() {
            let names: Vec<&str> = rig.cameras.iter().map(|c| c.name.as_str()).collect();
            return Err(c.err(K::InvalidValue, "world.cameras", name, format!("camera `{name}` is not in [[cameras]] (it has {})", names.join(", "))));
        }
    }
    for (i, cam) in rig.cameras.iter().enumerate() {
        let t = format!("world.cameras.{}", cam.name);
        let Some(o) = w.cameras.get(&cam.name) else {
            return Err(c.err_entry(K::MissingKey, "cameras", i, "name", format!("camera `{}` has no [world.cameras.{}] optics", cam.name, cam.name)));
        };
        c.positive(&t, "focal_px", &[o.focal_px])?;
        c.finite(&t, "principal_point_px", &o.principal_point_px.unwrap_or_default())?;
        for (key, v) in [("k1_rel", o.k1_rel), ("k2_rel", o.k2_rel), ("p1_rel", o.p1_rel), ("p2_rel", o.p2_rel), ("k3_rel", o.k3_rel)] {
            c.finite(&t, key, &[v])?;
        }
        c.fraction(&t, "vignetting_corner_fraction", &[o.vignetting_corner_fraction], "a corner cannot lose more than all its light")?;
        if o.vignetting_corner_fraction == 1.0 {
            return Err(c.err(K::InvalidValue, &t, "vignetting_corner_fraction", "1 leaves the corner black: nothing to correct"));
        }
        c.non_negative(&t, "psf_sigma_px", &[o.psf_sigma_px])?;
        c.non_negative(&t, "rolling_shutter_line_secs", &[o.rolling_shutter_line_secs])?;
        c.direction(&t, "up", o.up)?;
        if super::frame::rotation_from_forward_up(cam.forward, o.up).is_none() {
            return Err(c.err(K::Contradiction, &t, "up", format!("`up` is parallel to cameras[{i}].forward; it must fix the camera's roll")));
        }
        body_box(c, &t, o.body_box_min_m, o.body_box_max_m)?;
    }
    Ok(())
}

fn pan_tilt(c: &Checker, w: &WorldSpec) -> Checked {
    let t = "world.pan_tilt";
    let p = &w.pan_tilt;
    c.finite(t, "pan_axis_point_m", &p.pan_axis_point_m)?;
    c.direction(t, "pan_axis_direction", p.pan_axis_direction)?;
    c.finite(t, "tilt_axis_offset_m", &p.tilt_axis_offset_m)?;
    c.finite(t, "board_origin_at_zero_m", &p.board_origin_at_zero_m)?;
    c.finite(t, "axis_non_orthogonality_deg", &[p.axis_non_orthogonality_deg])?;
    if p.axis_non_orthogonality_deg.abs() >= 45.0 {
        return Err(c.err(K::InvalidValue, t, "axis_non_orthogonality_deg", format!("{}° is not below 45° in size", p.axis_non_orthogonality_deg)));
    }
    for key in ["encoder_step_deg", "backlash_deg", "vibration_amplitude_deg", "vibration_frequency_hz", "settle_secs"] {
        let v = match key {
            "encoder_step_deg" => p.encoder_step_deg,
            "backlash_deg" => p.backlash_deg,
            "vibration_amplitude_deg" => p.vibration_amplitude_deg,
            "vibration_frequency_hz" => p.vibration_frequency_hz,
            _ => p.settle_secs,
        };
        c.non_negative(t, key, &[v])?;
    }
    if p.vibration_amplitude_deg > 0.0 && p.vibration_frequency_hz == 0.0 {
        return Err(c.err(K::Contradiction, t, "vibration_frequency_hz", "a vibration with an amplitude needs a frequency above 0"));
    }
    Ok(())
}

fn board(c: &Checker, w: &WorldSpec) -> Checked {
    let t = "world.board";
    let b = &w.board;
    if b.tag_family != "tag36h11" {
        return Err(c.err(K::InvalidValue, t, "tag_family", format!("`{}` is not a supported tag family; expected tag36h11", b.tag_family)));
    }
    if b.tag_rows == 0 || b.tag_cols == 0 {
        return Err(c.err(K::InvalidValue, t, "tag_rows", "a board needs at least one row and one column of tags"));
    }
    let last = b.first_tag_id as u64 + b.tag_rows as u64 * b.tag_cols as u64;
    if last > TAG36H11_COUNT as u64 {
        return Err(c.err(K::InvalidValue, t, "first_tag_id", format!("tags {}..{} run past tag36h11's last id {}", b.first_tag_id, last - 1, TAG36H11_COUNT - 1)));
    }
    c.positive(t, "tag_size_m", &[b.tag_size_m])?;
    c.non_negative(t, "tag_gap_m", &[b.tag_gap_m])?;
    c.non_negative(t, "margin_m", &[b.margin_m])?;
    c.fraction(t, "paper_fraction", &[b.paper_fraction], "a surface reflects no more light than it receives")?;
    c.fraction(t, "ink_fraction", &[b.ink_fraction], "a surface reflects no more light than it receives")?;
    if !(b.ink_fraction < b.paper_fraction) {
        return Err(c.err(K::Contradiction, t, "ink_fraction", format!("{} is not darker than the paper's {}: the tags would not show", b.ink_fraction, b.paper_fraction)));
    }
    c.finite(t, "position_m", &b.position_m)?;
    c.finite(t, "rotation_xyz_deg", &b.rotation_xyz_deg)
}

fn object(c: &Checker, w: &WorldSpec) -> Checked {
    let t = "world.object";
    let o = &w.object;
    match (&o.mesh_file, &o.builtin) {
        (Some(_), Some(_)) => return Err(c.err(K::Contradiction, t, "builtin", "give mesh_file or builtin, not both")),
        (None, None) => return Err(c.err(K::MissingKey, t, "mesh_file", "the object needs mesh_file or builtin")),
        (None, Some(name)) if BuiltinObject::from_name(name).is_none() => {
            return Err(c.err(K::InvalidValue, t, "builtin", format!("`{name}` is not a built-in object; expected one of {}", BuiltinObject::NAMES.join(", "))));
        }
        _ => {}
    }
    c.finite(t, "position_m", &o.position_m)?;
    c.finite(t, "rotation_xyz_deg", &o.rotation_xyz_deg)?;
    c.fraction(t, "albedo_fraction", &o.albedo_fraction, PASSIVE)?;
    c.fraction(t, "f0_fraction", &o.f0_fraction, "Fresnel reflectance is at most 1")?;
    c.finite(t, "ggx_alpha_rel", &[o.ggx_alpha_rel])?;
    if let Err(e) = Material::new(o.albedo_fraction, o.f0_fraction, o.ggx_alpha_rel) {
        return Err(c.err(K::InvalidValue, t, "ggx_alpha_rel", e.to_string()));
    }
    if let Some(s) = &o.scan {
        let t = "world.object.scan";
        c.non_negative(t, "noise_m", &[s.noise_m])?;
        c.finite(t, "offset_m", &s.offset_m)?;
        c.finite(t, "decimate_to_fraction", &[s.decimate_to_fraction])?;
        if !(s.decimate_to_fraction > 0.0 && s.decimate_to_fraction <= 1.0) {
            return Err(c.err(K::InvalidValue, t, "decimate_to_fraction", format!("{} is not in (0, 1]", s.decimate_to_fraction)));
        }
    }
    Ok(())
}

fn sphere(c: &Checker, w: &WorldSpec) -> Checked {
    let Some(s) = &w.sphere else { return Ok(()) };
    let t = "world.sphere";
    if s.material != "chrome" {
        return Err(c.err(K::InvalidValue, t, "material", format!("`{}` is not a sphere material; expected chrome", s.material)));
    }
    c.finite(t, "centre_board_m", &s.centre_board_m)?;
    c.positive(t, "radius_m", &[s.radius_m])?;
    match (s.f0_fraction, s.n_rel, s.k_rel) {
        (Some(f0), None, None) => c.fraction(t, "f0_fraction", &f0, "Fresnel reflectance is at most 1"),
        (None, Some(n), Some(k)) => {
            c.positive(t, "n_rel", &n)?;
            c.non_negative(t, "k_rel", &k)
        }
        (Some(_), _, _) => Err(c.err(K::Contradiction, t, "f0_fraction", "give f0_fraction or n_rel and k_rel, not both")),
        (None, None, None) => Err(c.err(K::MissingKey, t, "f0_fraction", "chrome needs f0_fraction, or n_rel and k_rel")),
        (None, _, _) => Err(c.err(K::MissingKey, t, if s.n_rel.is_none() { "n_rel" } else { "k_rel" }, "give both n_rel and k_rel")),
    }
}
