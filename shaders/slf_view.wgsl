// The SLF viewer's pipeline (src/viewer): vertex-coloured triangles with a depth
// buffer, tone-mapped per fragment exactly as `vilcap render`'s PNG preview
// (src/viewer/src/tonemap.rs): Reinhard's x / (1 + x), then sRGB's curve, stored into a
// linear (non-sRGB) 8-bit target so the bytes are the encoded levels. The `p` overlay
// (src/viewer/src/overlay.rs): ψ from the file through its colour map in place of the
// radiance, or, where the file holds no ψ, the sampling density as a red tint.

struct Camera {
    clip_from_object: mat4x4<f32>,
    // x: the overlay — 0 off, 1 the sampling density (a proxy for ψ_h), 2 ψ.
    overlay: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    // (radiance · exposure · w, w), w = 1 where the SLF has data toward the eye.
    @location(1) colour: vec4<f32>,
    // (value · k, k): ψ with k = 1 where known (0: NaN), or the density with k = 1.
    @location(2) overlay: vec2<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec4<f32>,
    @location(1) overlay: vec2<f32>,
};

const PSI_MAX: f32 = 1.4142135;

// ψ's colour map (src/viewer/src/overlay.rs, PSI_STOPS): linear between dark blue,
// azure, pale green, orange and red at s = ψ / √2 = 0, ¼, ½, ¾, 1.
fn psi_colour(s: f32) -> vec3<f32> {
    let x = clamp(s, 0.0, 1.0) * 4.0;
    if (x < 1.0) {
        return mix(vec3<f32>(0.0, 0.0, 0.5), vec3<f32>(0.0, 0.5, 1.0), x);
    }
    if (x < 2.0) {
        return mix(vec3<f32>(0.0, 0.5, 1.0), vec3<f32>(0.5, 1.0, 0.5), x - 1.0);
    }
    if (x < 3.0) {
        return mix(vec3<f32>(0.5, 1.0, 0.5), vec3<f32>(1.0, 0.5, 0.0), x - 2.0);
    }
    return mix(vec3<f32>(1.0, 0.5, 0.0), vec3<f32>(1.0, 0.0, 0.0), x - 3.0);
}

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = camera.clip_from_object * vec4<f32>(v.position, 1.0);
    out.colour = v.colour;
    out.overlay = v.overlay;
    return out;
}

fn srgb(t: vec3<f32>) -> vec3<f32> {
    let high = 1.055 * pow(t, vec3<f32>(1.0 / 2.4)) - vec3<f32>(0.055);
    return select(high, 12.92 * t, t <= vec3<f32>(0.0031308));
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Perspective-correct interpolation of (rgb · w, w) and a division: the blend over
    // the corners with data, as the CPU renderer's barycentric blend. No data: black.
    var linear = vec3<f32>(0.0);
    if (in.colour.a > 1e-6) {
        linear = clamp(in.colour.rgb / in.colour.a, vec3<f32>(0.0), vec3<f32>(1e30));
    }
    let t = linear / (vec3<f32>(1.0) + linear);
    var shown = srgb(t);
    if (camera.overlay.x > 1.5) {
        // ψ over its range [0, √2]: dark blue to red; unknown: grey.
        shown = vec3<f32>(0.5);
        if (in.overlay.y > 1e-6) {
            shown = psi_colour(in.overlay.x / in.overlay.y / PSI_MAX);
        }
    } else if (camera.overlay.x > 0.5) {
        let under = clamp(1.0 - in.overlay.x, 0.0, 1.0);
        shown = mix(shown, vec3<f32>(1.0, 0.0, 0.0), 0.75 * under);
    }
    return vec4<f32>(shown, 1.0);
}
