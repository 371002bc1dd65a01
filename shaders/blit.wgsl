// Copies an offscreen render into egui's framebuffer inside a paint callback: one
// triangle covering the callback's viewport, one texel per pixel (textureLoad, no
// filtering, no blending). The inspector's 3D view is shown this way; drawing it as an
// egui image costs about three times as much on a software rasteriser.

@group(0) @binding(0) var source: texture_2d<f32>;

struct VsOut {
    @builtin(position) position: vec4<f32>,
    // 0..1 across the viewport, top-left origin.
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VsOut {
    // (0, 0), (2, 0), (0, 2) in uv: a triangle that covers the unit square.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: VsOut;
    out.position = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let size = vec2<f32>(textureDimensions(source));
    let texel = vec2<i32>(clamp(in.uv * size, vec2<f32>(0.0), size - vec2<f32>(1.0)));
    return textureLoad(source, texel, 0);
}
