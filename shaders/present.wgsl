// Present: put drive values on the projector's output texel for texel.
//
// The source holds drive values in [0, 1] per projector primary. They must reach the
// output unchanged: integer texel loads (no sampler, so nothing is filtered or
// interpolated), no colour conversion here, and the host renders into a non-sRGB
// target so nothing is encoded on store either.

// Any float-sampled 2-D texture: Rgba8Unorm uploads, or float textures from a
// compositing pass. The host checks that it is the output's size or 1×1 (a uniform
// field).
@group(0) @binding(0) var source: texture_2d<f32>;

// The frame code's cells (drivers/api frame_code.rs), drawn over the source: each a
// rectangle of output pixels [x0, x1) × [y0, y1) showing one drive value. The host
// fills this per frame; `count.x` is 0 for a frame without a code.
const MAX_CODE_CELLS: u32 = 32u;
struct CodeCells {
    count: vec4<u32>,
    rects: array<vec4<u32>, MAX_CODE_CELLS>,
    drives: array<vec4<f32>, MAX_CODE_CELLS>,
};
@group(0) @binding(1) var<uniform> code: CodeCells;

// One triangle that covers the viewport, from the vertex index alone (no buffers):
// index 0 → (-1, -1), 1 → (3, -1), 2 → (-1, 3).
@vertex
fn vs_main(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let x = f32(i32(index & 1u) * 4 - 1);
    let y = f32(i32(index >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    // frag.xy is the pixel centre (x + 0.5, y + 0.5) with y down, the same orientation
    // as texel rows, so floor gives the texel to load. Clamping maps every pixel to
    // texel (0, 0) for a 1×1 source and is the identity for a same-size one.
    let pixel = vec2<u32>(floor(frag.xy));
    for (var i = 0u; i < min(code.count.x, MAX_CODE_CELLS); i = i + 1u) {
        let r = code.rects[i];
        if (pixel.x >= r.x && pixel.x < r.z && pixel.y >= r.y && pixel.y < r.w) {
            return vec4<f32>(code.drives[i].rgb, 1.0);
        }
    }
    let last = vec2<i32>(textureDimensions(source)) - vec2<i32>(1);
    let texel = min(vec2<i32>(floor(frag.xy)), last);
    let v = textureLoad(source, texel, 0);
    // Alpha is not a projector primary; keep it opaque.
    return vec4<f32>(v.rgb, 1.0);
}
