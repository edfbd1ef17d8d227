//! Tests of the geometry module against answers known in closed form (the analytic
//! sphere, the pinhole projection) and against brute force.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use vilcap_scene::mesh::builtin::{default_object, uv_sphere};
use vilcap_scene::mesh::Mesh;

use super::vec3::{dot, norm, sub};
use super::*;

/// Distance to the analytic sphere of radius r at the origin, if the ray meets it.
fn sphere_t(ray: &Ray, r: f64) -> Option<f64> {
    let b = dot(ray.origin_m, ray.dir);
    let c = dot(ray.origin_m, ray.origin_m) - r * r;
    let disc = b * b - c;
    (disc >= 0.0).then(|| -b - disc.sqrt()).filter(|t| *t > 0.0)
}

/// splitmix64 → [0, 1): a fixed-seed stream for the non-proptest loops.
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn unit(state: &mut u64) -> [f64; 3] {
    let z = 2.0 * uniform(state) - 1.0;
    let phi = 2.0 * std::f64::consts::PI * uniform(state);
    let s = (1.0 - z * z).sqrt();
    [s * phi.cos(), s * phi.sin(), z]
}

#[test]
fn sphere_mesh_hits_agree_with_the_analytic_sphere_within_the_tessellation_error() {
    let r = 0.05;
    let (segments, rings) = (64u32, 32u32);
    let bvh = Bvh::build(&uv_sphere(r, segments, rings)).unwrap();
    // Every point of an inscribed face is within half a cell's diagonal (angle) of a
    // vertex, so the mesh lies between r·cos(δ) and r.
    let dtheta = std::f64::consts::PI / rings as f64;
    let dphi = 2.0 * std::f64::consts::PI / segments as f64;
    let delta = 0.5 * (dtheta * dtheta + dphi * dphi).sqrt();
    let r_inner = r * delta.cos();
    let mut s = 7u64;
    let (mut hits, mut misses) = (0, 0);
    for _ in 0..2000 {
        let origin = unit(&mut s).map(|c| c * 0.2);
        // Aim near the sphere so a share of rays graze and miss.
        let target = unit(&mut s).map(|c| c * 0.08 * uniform(&mut s));
        let ray = Ray::new(origin, sub(target, origin)).unwrap();
        let closest_approach = norm(ray.at(-dot(ray.origin_m, ray.dir)));
        match bvh.closest_hit(&ray) {
            Some(h) => {
                hits += 1;
                let radius = norm(h.position_m);
                assert!(radius <= r * (1.0 + 1e-12) && radius >= r_inner * (1.0 - 1e-12), "radius {radius}");
                assert!(closest_approach <= r * (1.0 + 1e-12), "hit a mesh outside the sphere");
                let t_sphere = sphere_t(&ray, r).unwrap();
                // The mesh is inside the sphere: its hit is later, by at most the chord
                // through the shell between r_inner and r.
                let shell_m = 2.0 * (r * r - r_inner * r_inner).sqrt();
                assert!(h.t_m >= t_sphere - 1e-12 && h.t_m - t_sphere <= shell_m, "{} vs {t_sphere}", h.t_m);
                assert!((norm(sub(ray.at(h.t_m), h.position_m))) < 1e-12, "position is on the ray");
                assert!(h.front_face && dot(h.geometric_normal, ray.dir) < 0.0);
                // Shading normal: the sphere's exact normals interpolated, so radial to
                // within the cell's angle.
                let radial = h.position_m.map(|c| c / radius);
                assert!(dot(h.shading_normal, radial) > delta.cos(), "{:?}", h.shading_normal);
                assert!((h.barycentric.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                assert!(h.uv.is_some());
            }
            None => {
                misses += 1;
                assert!(closest_approach >= r_inner * (1.0 - 1e-12), "missed at closest approach {closest_approach}");
            }
        }
    }
    assert!(hits > 500 && misses > 100, "{hits} hits, {misses} misses: the rays must test both");
}

fn agree(bvh: &Bvh, ray: &Ray) -> Result<(), TestCaseError> {
    let (a, b) = (bvh.closest_hit(ray), bvh.closest_hit_brute_force(ray));
    match (a, b) {
        (None, None) => {}
        (Some(a), Some(b)) => {
            prop_assert_eq!(a.triangle, b.triangle);
            prop_assert_eq!(a.t_m, b.t_m);
        }
        _ => prop_assert!(false, "bvh {:?} vs brute force {:?}", a.map(|h| h.t_m), b.map(|h| h.t_m)),
    }
    // An any-hit query agrees with the closest hit.
    prop_assert_eq!(bvh.occluded(ray, f64::INFINITY), a.is_some());
    Ok(())
}

fn default_bvh() -> &'static Bvh {
    static BVH: std::sync::OnceLock<Bvh> = std::sync::OnceLock::new();
    BVH.get_or_init(|| Bvh::build(&default_object()).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn bvh_and_brute_force_give_the_same_hits_on_random_rays(
        o in prop::array::uniform3(-0.15f64..0.15),
        t in prop::array::uniform3(-0.05f64..0.05),
        d in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let bvh = default_bvh();
        // From outside toward the object, and from anywhere in any direction (inside too).
        if let Ok(ray) = Ray::new(o, sub(t, o)) { agree(bvh, &ray)?; }
        if let Ok(ray) = Ray::new(t, d) { agree(bvh, &ray)?; }
    }
}

#[test]
fn rays_along_axes_and_through_vertices_agree_with_brute_force() {
    let bvh = default_bvh();
    let mesh = bvh.mesh();
    let mut checked = 0;
    for (k, &p) in mesh.positions_m.iter().enumerate().step_by(97) {
        for dir in [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]] {
            let origin = sub(p, dir.map(|c| c * 0.2));
            let ray = Ray::new(origin, dir).unwrap();
            agree(bvh, &ray).unwrap();
            assert!(bvh.closest_hit(&ray).is_some(), "a ray through vertex {k} must hit");
            checked += 1;
        }
    }
    assert!(checked > 100);
}

#[test]
fn the_build_is_deterministic() {
    let a = Bvh::build(&default_object()).unwrap();
    let b = Bvh::build(&default_object()).unwrap();
    assert_eq!(a.node_count(), b.node_count());
    let mut s = 3u64;
    for _ in 0..200 {
        let ray = Ray::new(unit(&mut s).map(|c| c * 0.2), unit(&mut s)).unwrap();
        assert_eq!(a.closest_hit(&ray), b.closest_hit(&ray));
    }
}

#[test]
fn occlusion_respects_the_distance_limit() {
    let bvh = Bvh::build(&uv_sphere(0.05, 32, 16)).unwrap();
    let toward = Ray::new([0.0, 0.0, 0.2], [0.0, 0.0, -1.0]).unwrap();
    let t_hit = bvh.closest_hit(&toward).unwrap().t_m;
    assert!((t_hit - 0.15).abs() < 1e-9, "{t_hit}: the pole is a vertex");
    assert!(!bvh.occluded(&toward, 0.14), "the sphere is beyond max_t");
    assert!(bvh.occluded(&toward, 0.16));
    let away = Ray::new([0.0, 0.0, 0.2], [0.0, 0.0, 1.0]).unwrap();
    assert!(!bvh.occluded(&away, f64::INFINITY));
    // A plate between a point and the sphere shadows it.
    let mut scene = uv_sphere(0.05, 32, 16);
    let base = scene.positions_m.len() as u32;
    scene.positions_m.extend([[-1.0, -1.0, 0.1], [1.0, -1.0, 0.1], [0.0, 1.0, 0.1]]);
    if let Some(n) = scene.normals.as_mut() {
        n.extend([[0.0, 0.0, 1.0]; 3]);
    }
    if let Some(uv) = scene.uvs.as_mut() {
        uv.extend([[0.0; 2]; 3]);
    }
    scene.triangles.push([base, base + 1, base + 2]);
    let shadowed = Bvh::build(&scene).unwrap();
    let up = Ray::new([0.0, 0.0, 0.051], [0.0, 0.0, 1.0]).unwrap();
    assert!(shadowed.occluded(&up, 1.0) && !bvh.occluded(&up, 1.0));
    assert!(!shadowed.occluded(&up, 0.04), "the plate is 0.049 m away");
}

#[test]
fn shadow_origins_stop_a_smooth_convex_sphere_from_shadowing_itself() {
    // Coarse on purpose: the flat faces are far from the shading normals.
    let bvh = Bvh::build(&uv_sphere(1.0, 12, 6)).unwrap();
    let mut s = 11u64;
    let (mut flat_blocked, mut fixed_blocked, mut tried) = (0, 0, 0);
    for _ in 0..400 {
        let o = unit(&mut s).map(|c| c * 3.0);
        let Some(h) = bvh.closest_hit(&Ray::new(o, o.map(|c| -c)).unwrap()) else { continue };
        for _ in 0..20 {
            let d = unit(&mut s);
            let c = dot(d, h.shading_normal);
            if !(c > 1e-6 && c < 0.3) {
                continue;
            }
            tried += 1;
            let eps = 1e-9;
            if bvh.occluded_between(&Ray::new(h.position_m, d).unwrap(), eps, f64::INFINITY) {
                flat_blocked += 1;
            }
            if bvh.occluded_between(&Ray::new(bvh.shadow_origin(&h), d).unwrap(), eps, f64::INFINITY) {
                fixed_blocked += 1;
            }
        }
    }
    assert!(tried > 500, "{tried}");
    assert!(flat_blocked > 20, "the test must show the artefact: {flat_blocked} of {tried}");
    assert_eq!(fixed_blocked, 0, "{fixed_blocked} of {tried} blocked from the shadow origin");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    assert!(matches!(Ray::new([0.0; 3], [0.0; 3]), Err(GeometryError::InvalidRay { .. })));
    assert!(Ray::new([f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0]).is_err());
    let bad = Mesh { positions_m: vec![[0.0; 3]; 3], triangles: vec![[0, 1, 7]], ..Default::default() };
    assert!(matches!(Bvh::build(&bad), Err(GeometryError::InvalidMesh(_))));
    let nan = Mesh { positions_m: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0]], triangles: vec![[0, 1, 2]], ..Default::default() };
    assert!(Bvh::build(&nan).is_err());
    let empty = Bvh::build(&Mesh::default()).unwrap();
    assert!(empty.closest_hit(&Ray::new([0.0; 3], [1.0, 0.0, 0.0]).unwrap()).is_none());
    assert!(Camera::new(0, 10, 1.0, 1.0, 0.0, 0.0, Isometry3::identity()).is_err());
    assert!(Camera::new(10, 10, -1.0, 1.0, 0.0, 0.0, Isometry3::identity()).is_err());
    assert!(Camera::look_at(10, 10, 0.5, [0.0; 3], [0.0; 3], [0.0, 0.0, 1.0]).is_err());
    assert!(Camera::look_at(10, 10, 0.5, [0.0; 3], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]).is_err());
}

fn tilted_camera() -> Camera {
    let rotation = UnitQuaternion::from_euler_angles(0.3, -0.7, 2.1);
    let world_from_camera = Isometry3::from_parts(Translation3::new(0.1, -0.2, 0.3), rotation);
    Camera::new(640, 480, 800.0, 790.0, 321.3, 238.7, world_from_camera).unwrap()
}

#[test]
fn the_ray_through_the_principal_point_is_the_optical_axis() {
    let cam = tilted_camera();
    let ray = cam.ray_through_pixel(cam.cx_px, cam.cy_px).unwrap();
    let axis = cam.world_from_camera.rotation * Vector3::z();
    assert!((Vector3::from(ray.dir) - axis).norm() < 1e-15, "{:?} vs {axis:?}", ray.dir);
    assert_eq!(ray.origin_m, [0.1, -0.2, 0.3]);
    // x right, y down: a pixel to the right and below tilts the ray along camera +x, +y.
    let off = cam.ray_through_pixel(cam.cx_px + 10.0, cam.cy_px + 10.0).unwrap();
    let local = cam.world_from_camera.rotation.inverse() * Vector3::from(off.dir);
    assert!(local.x > 0.0 && local.y > 0.0 && local.z > 0.0);
}

#[test]
fn projecting_a_hit_point_with_the_calibration_type_returns_the_pixel() {
    let bvh = Bvh::build(&default_object()).unwrap();
    let cam = Camera::look_at(64, 48, 0.4, [0.25, -0.1, 0.12], [0.0; 3], [0.0, 0.0, 1.0]).unwrap();
    let k = cam.intrinsics();
    k.validate().unwrap();
    let camera_from_world = k.camera_from_world();
    let mut hits = 0;
    for row in (0..48).step_by(3) {
        for col in (0..64).step_by(3) {
            let ray = cam.ray_through_pixel(col as f64, row as f64).unwrap();
            let Some(h) = bvh.closest_hit(&ray) else { continue };
            hits += 1;
            let p = k.project(&(camera_from_world * Point3::from(h.position_m))).unwrap();
            assert!((p.x - col as f64).abs() < 1e-9 && (p.y - row as f64).abs() < 1e-9, "({col}, {row}) -> {p:?}");
            let q = cam.project(h.position_m).unwrap();
            assert!((q[0] - col as f64).abs() < 1e-9 && (q[1] - row as f64).abs() < 1e-9);
        }
    }
    assert!(hits > 50, "{hits}: the object must fill part of the view");
    // And back: from the intrinsics, the same camera.
    let again = Camera::from_intrinsics(&k).unwrap();
    let r1 = cam.ray_through_pixel(5.0, 7.0).unwrap();
    let r2 = again.ray_through_pixel(5.0, 7.0).unwrap();
    assert!(norm(sub(r1.dir, r2.dir)) < 1e-12 && norm(sub(r1.origin_m, r2.origin_m)) < 1e-12);
}
