// Compose: one projector frame of the probe, per pixel (image-formation.md, Driving the
// projector and HDR levels). The CPU reference is vilcap-illumination's compose/ and
// levels/ modules; every step here is written as it is written there, in f32.
//
// For projector pixel p: r = normalise(s(p) − o_t); the probe direction R_env R_tᵀ r;
// the probe averaged over the pixel's solid angle |A(p)·r| / |s(p) − o_t|² (trilinear
// over the mip chain by hand, with texel loads); q = S_l M⁻¹ C · value / G(p) in
// projector primaries; the HDR split of q from its own level down to the frame's level
// for the pixel's region; the drive k of that level, or 0.

struct Params {
    // Rows of probe_from_world (xyz; w unused).
    probe_from_world_0: vec4<f32>,
    probe_from_world_1: vec4<f32>,
    probe_from_world_2: vec4<f32>,
    // o_t in the rig frame, metres (w unused).
    object_point: vec4<f32>,
    width: u32,
    height: u32,
    level_min: i32,
    level_count: u32,
    mip_count: u32,
    region_count: u32,
    use_mask: u32,
    // Offsets (in u32 words) into `tables`.
    showable_offset: u32,
    pow10_offset: u32,
    region_offset: u32,
    mip_offset: u32,
    row_sr_offset: u32,
    showable_index_offset: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// Two vec4 per pixel: (s(p).xyz, G(p)) and (A(p).xyz, bitcast region).
@group(0) @binding(1) var<storage, read> pixels: array<vec4<f32>>;
// Every mip level's RGBA texels, level after level.
@group(0) @binding(2) var<storage, read> probe: array<vec4<f32>>;
// showable: 3 × 256 f32 (ĝ_k per primary); showable_index: 3 × 4097 u32, per primary
// the largest k with ĝ_k ≤ b/4096 (packing.rs, showable_index); pow10: 10^L for L = level_min − 30 …
// level_min + 30 … laid out as index L − level_min + 30; region: 12 words per region
// (9 f32 of S_l M⁻¹ C row by row, then the frame's level as i32 or i32 min for none,
// two unused); mip: 3 u32 per level (offset in texels, width, height); row_sr: the
// exact solid angle of a level-0 texel per row.
@group(0) @binding(3) var<storage, read> tables: array<u32>;
// One bit per pixel, 1 = lit (when use_mask is 1).
@group(0) @binding(4) var<storage, read> mask: array<u32>;
// The frame: one u32 per pixel, row 0 at the top, drive k of R, G, B in bytes 0, 1, 2.
// (A storage buffer, not a storage texture: lavapipe's image stores cost more than the
// rest of this shader.)
@group(0) @binding(5) var<storage, read_write> output: array<u32>;

const PI: f32 = 3.14159265358979323846;
const NO_LEVEL: i32 = -2147483647 - 1;

fn table_f32(i: u32) -> f32 {
    return bitcast<f32>(tables[i]);
}

fn showable(primary: u32, k: u32) -> f32 {
    return table_f32(params.showable_offset + primary * 256u + k);
}

fn pow10(level: i32) -> f32 {
    return table_f32(params.pow10_offset + u32(level - params.level_min + 30));
}

const SHOWABLE_BUCKETS: u32 = 4096u;

// The largest k with ĝ_k ≤ t, for t in [0, 1]: what 8 halvings over the 256 entries
// find, searched between the bucket index's two entries around t (one or two reads
// where the 8 halvings take 8; more only on a flat low end).
fn floor_index(primary: u32, t: f32) -> u32 {
    let b = min(u32(t * f32(SHOWABLE_BUCKETS)), SHOWABLE_BUCKETS);
    let row = params.showable_index_offset + primary * (SHOWABLE_BUCKETS + 1u);
    var lo = tables[row + b];
    var hi = tables[row + min(b + 1u, SHOWABLE_BUCKETS)];
    loop {
        if lo >= hi {
            break;
        }
        let mid = (lo + hi + 1u) / 2u;
        if showable(primary, mid) <= t {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

// The drive of `level` in the split of q, from q's own level down.
fn split_drive(q: f32, primary: u32, level: i32) -> u32 {
    if !(q > 0.0) || q > 3.0e38 {
        return 0u;
    }
    let level_max = params.level_min + i32(params.level_count) - 1;
    var own = level_max;
    for (var l = params.level_min; l <= level_max; l = l + 1) {
        if q <= pow10(l) {
            own = l;
            break;
        }
    }
    if level > own {
        return 0u;
    }
    var t = q * pow10(-own);
    var l = own;
    loop {
        var shown = t;
        if !(t < 1.0) {
            shown = 1.0;
        }
        let k = floor_index(primary, shown);
        if l == level {
            return k;
        }
        t = (t - showable(primary, k)) * 10.0;
        l = l - 1;
    }
    return 0u;
}

// One mip level's place in `probe`: read from `tables` once per bilinear sample, not
// per tap (each storage read costs a scalar load per lane on a software rasteriser).
struct Mip {
    offset: u32,
    w: i32,
    h: i32,
}

fn mip_level(level: u32) -> Mip {
    let base = params.mip_offset + 3u * level;
    return Mip(tables[base], i32(tables[base + 1u]), i32(tables[base + 2u]));
}

fn probe_texel(m: Mip, x: i32, y: i32) -> vec3<f32> {
    // Columns wrap: bilinear taps lie in [-1, w], so one add or subtract suffices, and
    // a select is far cheaper than an integer remainder on a software rasteriser
    // (lavapipe runs `%` lane by lane).
    let xi = select(select(x, x - m.w, x >= m.w), x + m.w, x < 0);
    let yi = clamp(y, 0, m.h - 1);
    return probe[m.offset + u32(yi * m.w + xi)].xyz;
}

fn bilinear(level: u32, u: f32, v: f32) -> vec3<f32> {
    let m = mip_level(level);
    let x = u * f32(m.w) - 0.5;
    let y = v * f32(m.h) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let xi = i32(x0);
    let yi = i32(y0);
    let a = probe_texel(m, xi, yi);
    let b = probe_texel(m, xi + 1, yi);
    let c = probe_texel(m, xi, yi + 1);
    let d = probe_texel(m, xi + 1, yi + 1);
    let top = a + (b - a) * fx;
    let bottom = c + (d - c) * fx;
    return top + (bottom - top) * fy;
}

fn sample_probe(u: f32, v: f32, pixel_sr: f32) -> vec3<f32> {
    let h0 = tables[params.mip_offset + 2u];
    let row = min(u32(v * f32(h0)), h0 - 1u);
    let texel_sr = table_f32(params.row_sr_offset + row);
    let lod = clamp(0.5 * log2(pixel_sr / texel_sr), 0.0, f32(params.mip_count - 1u));
    let lo = floor(lod);
    let frac = lod - lo;
    let a = bilinear(u32(lo), u, v);
    if frac == 0.0 || u32(lo) + 1u >= params.mip_count {
        return a;
    }
    let b = bilinear(u32(lo) + 1u, u, v);
    return a + (b - a) * frac;
}

@compute @workgroup_size(8, 8, 1)
fn cs_main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let i = id.y * params.width + id.x;
    if params.use_mask == 1u && ((mask[i / 32u] >> (i % 32u)) & 1u) == 0u {
        output[i] = 0u;
        return;
    }
    let sg = pixels[2u * i];
    let ar = pixels[2u * i + 1u];
    let gain = sg.w;
    // NaN compares false: off-screen pixels (s = NaN) and G = 0 show nothing.
    if !(gain > 0.0) || !(sg.x == sg.x) {
        output[i] = 0u;
        return;
    }
    let region = bitcast<u32>(ar.w);
    let rbase = params.region_offset + 12u * region;
    let frame_level = bitcast<i32>(tables[rbase + 9u]);
    if frame_level == NO_LEVEL {
        output[i] = 0u;
        return;
    }
    let r = sg.xyz - params.object_point.xyz;
    let dist2 = r.x * r.x + r.y * r.y + r.z * r.z;
    let inv_dist = 1.0 / sqrt(dist2);
    let rn = r * inv_dist;
    let pixel_sr = abs(ar.x * rn.x + ar.y * rn.y + ar.z * rn.z) / dist2;
    let m0 = params.probe_from_world_0.xyz;
    let m1 = params.probe_from_world_1.xyz;
    let m2 = params.probe_from_world_2.xyz;
    let d = vec3<f32>(
        m0.x * rn.x + m0.y * rn.y + m0.z * rn.z,
        m1.x * rn.x + m1.y * rn.y + m1.z * rn.z,
        m2.x * rn.x + m2.y * rn.y + m2.z * rn.z,
    );
    let horizontal = sqrt(d.x * d.x + d.y * d.y);
    let theta = atan2(horizontal, d.z);
    let phi = atan2(d.y, d.x);
    var u = (phi + PI) * (0.5 / PI);
    if u >= 1.0 {
        u = u - 1.0;
    }
    let v = theta * (1.0 / PI);
    let value = sample_probe(u, v, pixel_sr);
    let inv_gain = 1.0 / gain;
    var packed = 0u;
    for (var k = 0u; k < 3u; k = k + 1u) {
        let c0 = table_f32(rbase + 3u * k);
        let c1 = table_f32(rbase + 3u * k + 1u);
        let c2 = table_f32(rbase + 3u * k + 2u);
        let q = (c0 * value.x + c1 * value.y + c2 * value.z) * inv_gain;
        packed = packed | (split_drive(q, k, frame_level) << (8u * k));
    }
    output[i] = packed;
}
