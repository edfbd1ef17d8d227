// Compose: projector frames of the probe, per pixel (image-formation.md, Driving the
// projector and HDR levels). The CPU reference is vilcap-illumination's compose/ and
// levels/ modules; every step here is written as it is written there, in f32.
//
// For projector pixel p: r = normalise(s(p) − o_t); the probe direction R_env R_tᵀ r;
// the probe averaged over the pixel's solid angle |A(p)·r| / |s(p) − o_t|² (trilinear
// over the mip chain by hand, with texel loads); q = S_l M⁻¹ C · value / G(p) in
// projector primaries; the HDR split of q from its own level down; the drive k of each
// level, or 0.
//
// Two entry points, because the frames of one pose differ only in the level each
// region shows: `cs_pose` does all of the above once per pose (and per probe and
// mask) and keeps every level's drives in `level_drives`; `cs_frame` then makes a
// frame by picking, per pixel, the level its region shows in this frame.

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
// showable: 3 × 256 f32 (ĝ_k per primary); showable_index (at a multiple of 4 words,
// read through `tables4`): 3 × 16 385 vec4<u32>, per primary and bucket b (of
// u = t^¼, 16 384 buckets) the least and largest k with ĝ_k ≤ t over the bucket
// (lo | hi << 8), then ĝ_lo, ĝ_lo+1, ĝ_lo+2 (packing.rs, showable_index); pow10: 10^L for L = level_min − 30 …
// level_min + 30 … laid out as index L − level_min + 30; region: 12 words per region
// (9 f32 of S_l M⁻¹ C row by row, then the frame's level as i32 or i32 min for none,
// two unused); mip: 3 u32 per level (offset in texels, width, height); row_sr: the
// exact solid angle of a level-0 texel per row.
@group(0) @binding(3) var<storage, read> tables: array<u32>;
// The same buffer as `tables`, read 16 bytes at a time (one load, not three, per lane).
@group(0) @binding(7) var<storage, read> tables4: array<vec4<u32>>;
// One bit per pixel, 1 = lit (when use_mask is 1).
@group(0) @binding(4) var<storage, read> mask: array<u32>;
// The frame: one u32 per pixel, row 0 at the top, drive k of R, G, B in bytes 0, 1, 2.
// (A storage buffer, not a storage texture: lavapipe's image stores cost more than the
// rest of this shader.)
@group(0) @binding(5) var<storage, read_write> output: array<u32>;
// The pose's drives, level-major: word (L − level_min) · width · height + pixel, packed
// like `output`.
@group(0) @binding(6) var<storage, read_write> level_drives: array<u32>;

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

const SHOWABLE_BUCKETS: u32 = 16384u;

struct Shown {
    drive: u32,
    value: f32,
}

// The largest k with ĝ_k ≤ t, for t in [0, 1], and ĝ_k: what 8 halvings over the 256
// entries find. The bucket of t holds the ends of k's range and ĝ of its first three
// values; where the range is at most three values (every bucket of a smooth response)
// two comparisons decide, else k is searched between the ends.
fn floor_shown(primary: u32, t: f32) -> Shown {
    let b = min(u32(sqrt(sqrt(t)) * f32(SHOWABLE_BUCKETS)), SHOWABLE_BUCKETS);
    let entry = tables4[params.showable_index_offset / 4u + primary * (SHOWABLE_BUCKETS + 1u) + b];
    var lo = entry.x & 0xFFu;
    var hi = entry.x >> 8u;
    if hi <= lo + 2u {
        let g1 = bitcast<f32>(entry.z);
        let g2 = bitcast<f32>(entry.w);
        let up1 = g1 <= t;
        let up2 = g2 <= t;
        let k = lo + select(0u, 1u, up1) + select(0u, 1u, up2);
        return Shown(k, select(select(bitcast<f32>(entry.y), g1, up1), g2, up2));
    }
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
    return Shown(lo, showable(primary, lo));
}

// The split of q (projector primaries) from each primary's own level down, over the
// values the pixel can show: per level from the top, the packed drives of the three
// primaries, written to `level_drives` for pixel `i`. A primary's own level is the
// lowest that holds it (the top level above that, with Λ = 1 and the excess clipped);
// each level shows the residual carried from the one above, times ten.
// (Three scalars, not a vec3 indexed by primary: a software rasteriser spills an
// indexed vector to memory.)
fn split_all(i: u32, q: vec3<f32>) {
    let n = params.width * params.height;
    let level_max = params.level_min + i32(params.level_count) - 1;
    let own_r = own_level(q.x);
    let own_g = own_level(q.y);
    let own_b = own_level(q.z);
    var t_r = q.x * pow10(-own_r);
    var t_g = q.y * pow10(-own_g);
    var t_b = q.z * pow10(-own_b);
    for (var l = level_max; l >= params.level_min; l = l - 1) {
        var packed = 0u;
        if l <= own_r {
            let s = split_step(0u, t_r);
            packed = s.drive;
            t_r = s.rest;
        }
        if l <= own_g {
            let s = split_step(1u, t_g);
            packed = packed | (s.drive << 8u);
            t_g = s.rest;
        }
        if l <= own_b {
            let s = split_step(2u, t_b);
            packed = packed | (s.drive << 16u);
            t_b = s.rest;
        }
        level_drives[u32(l - params.level_min) * n + i] = packed;
    }
}

// The lowest level that holds q (the top level above that); below the lowest level
// for a value the pixel cannot show at all (not positive, or not finite), so that no
// level shows it.
fn own_level(q: f32) -> i32 {
    if !(q > 0.0) || q > 3.0e38 {
        return params.level_min - 1;
    }
    let level_max = params.level_min + i32(params.level_count) - 1;
    // ⌈log10 q⌉ is the answer or next to it; the table's powers (the CPU's) decide.
    var l = clamp(i32(ceil(log2(q) * 0.30102999566)), params.level_min, level_max);
    if l < level_max && q > pow10(l) {
        l = l + 1;
    }
    if l > params.level_min && q <= pow10(l - 1) {
        l = l - 1;
    }
    return l;
}

struct SplitStep {
    drive: u32,
    rest: f32,
}

// One level of the split: the drive that shows t (at most 1) and the residual carried
// to the level below, times ten.
fn split_step(primary: u32, t: f32) -> SplitStep {
    var shown = t;
    if !(shown < 1.0) {
        shown = 1.0;
    }
    let k = floor_shown(primary, shown);
    return SplitStep(k.drive, (t - k.value) * 10.0);
}

fn clear_levels(i: u32) {
    let n = params.width * params.height;
    for (var l = 0u; l < params.level_count; l = l + 1u) {
        level_drives[l * n + i] = 0u;
    }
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

// Once per pose: every level's drives of every pixel.
@compute @workgroup_size(8, 8, 1)
fn cs_pose(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.width || id.y >= params.height {
        return;
    }
    let i = id.y * params.width + id.x;
    if params.use_mask == 1u && ((mask[i / 32u] >> (i % 32u)) & 1u) == 0u {
        clear_levels(i);
        return;
    }
    let sg = pixels[2u * i];
    let ar = pixels[2u * i + 1u];
    let gain = sg.w;
    // NaN compares false: off-screen pixels (s = NaN) and G = 0 show nothing.
    if !(gain > 0.0) || !(sg.x == sg.x) {
        clear_levels(i);
        return;
    }
    let region = bitcast<u32>(ar.w);
    let rbase = params.region_offset + 12u * region;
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
    var q = vec3<f32>(0.0, 0.0, 0.0);
    for (var k = 0u; k < 3u; k = k + 1u) {
        let c0 = table_f32(rbase + 3u * k);
        let c1 = table_f32(rbase + 3u * k + 1u);
        let c2 = table_f32(rbase + 3u * k + 2u);
        q[k] = (c0 * value.x + c1 * value.y + c2 * value.z) * inv_gain;
    }
    split_all(i, q);
}

// Per frame: each pixel shows the level its region shows in this frame (or nothing).
// Pixels off the screen, masked or unlit hold zeros at every level.
// Dispatched as rows of 1024 workgroups (FRAME_GROUPS_PER_ROW in composer.rs; a dispatch's dimension is
// limited to 65 535 groups).
@compute @workgroup_size(64, 1, 1)
fn cs_frame(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = params.width * params.height;
    let i = id.y * groups.x * 64u + id.x;
    if i >= n {
        return;
    }
    let region = bitcast<u32>(pixels[2u * i + 1u].w);
    if region >= params.region_count {
        output[i] = 0u;
        return;
    }
    let frame_level = bitcast<i32>(tables[params.region_offset + 12u * region + 9u]);
    if frame_level == NO_LEVEL {
        output[i] = 0u;
        return;
    }
    output[i] = level_drives[u32(frame_level - params.level_min) * n + i];
}
