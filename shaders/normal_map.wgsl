// The mesh pass of tbn-render: the assignment's normal mapping (eye vector in tangent
// space), the same shading with the TBN applied per fragment, lighting without a normal map,
// and the debug views. Every light is the assignment's Lambert eye-light: the light sits at
// the eye, intensity = max(N · E, 0) times the base colour.
//
// Conventions (each pinned by a test in crates/tbn-render/tests):
// - tangent.w is glTF's sign: bitangent = cross(N, T) * w (rebuilt here, never stored);
// - the normal texture is linear data, decoded from [0, 1] to [-1, 1]; it is "green up"
//   (OpenGL, glTF); a DirectX map is read with FLAG_FLIP_GREEN;
// - normalTexture.scale multiplies the decoded x and y before normalising (glTF 2.0);
// - UVs arrive with the GPU's top-left origin (tbn-render's prepare converts OBJ's);
// - back faces of double-sided materials are lit with the reversed N, T and B (glTF 2.0,
//   "Double Sided"), as the Khronos sample renderer does;
// - each texture samples its own UV set with its own sampler: the normal map the set the
//   tangents come from (`uv`), the base colour `uv_base`.
//
// The FLAG_ and VIEW_ constants have twins in crates/tbn-render/src/uniforms.rs, checked
// by crates/tbn-render/tests/shaders.rs.

struct Camera {
    view: mat4x4<f32>,
    proj: mat4x4<f32>,
};

struct Object {
    model_view: mat4x4<f32>,
    // Inverse transpose of model_view, for normals under non-uniform scale.
    normal_matrix: mat4x4<f32>,
    // Model matrix alone, for the world-space debug colours.
    model: mat4x4<f32>,
    model_normal: mat4x4<f32>,
};

const FLAG_FLIP_GREEN: u32 = 1u;
const FLAG_TWO_CHANNEL: u32 = 2u;
const FLAG_BASE_TEXTURE: u32 = 4u;
const FLAG_DOUBLE_SIDED: u32 = 8u;

const VIEW_TANGENT: u32 = 0u;
const VIEW_BITANGENT: u32 = 1u;
const VIEW_NORMAL: u32 = 2u;
const VIEW_HANDEDNESS: u32 = 3u;
const VIEW_UV: u32 = 4u;
const VIEW_TEXEL_NORMAL: u32 = 5u;
const VIEW_SHADING_NORMAL: u32 = 6u;

struct Material {
    base_color: vec4<f32>,
    // KHR_texture_transform of the normal texture and of the base colour texture, as the
    // columns of 3x3 matrices (padded to vec4).
    normal_uv_0: vec4<f32>,
    normal_uv_1: vec4<f32>,
    normal_uv_2: vec4<f32>,
    base_uv_0: vec4<f32>,
    base_uv_1: vec4<f32>,
    base_uv_2: vec4<f32>,
    normal_scale: f32,
    flags: u32,
    view: u32,
    // Degrees of method difference that map to the top of the heat scale.
    diff_max_deg: f32,
};

@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var<uniform> object: Object;
@group(0) @binding(2) var<uniform> material: Material;
@group(0) @binding(3) var base_texture: texture_2d<f32>;
@group(0) @binding(4) var normal_texture: texture_2d<f32>;
@group(0) @binding(5) var base_sampler: sampler;
@group(0) @binding(6) var normal_sampler: sampler;

struct PlainIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(6) uv_base: vec2<f32>,
};

struct TangentIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    @location(6) uv_base: vec2<f32>,
};

struct ExplicitIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    @location(4) bitangent: vec3<f32>,
    @location(6) uv_base: vec2<f32>,
};

struct DiffIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(5) diff_deg: f32,
    @location(6) uv_base: vec2<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    // View-space normal and eye vector (the eye is at the view-space origin).
    @location(1) normal_view: vec3<f32>,
    @location(2) eye_view: vec3<f32>,
    // The assignment's eye vector in tangent space: M' · E with M' = transpose(TBN).
    @location(3) eye_tangent: vec3<f32>,
    // View-space T and B for the per-fragment (world-space) variant.
    @location(4) tangent_view: vec3<f32>,
    @location(5) bitangent_view: vec3<f32>,
    // World-space frame for the debug colours; w of the tangent is the handedness.
    @location(6) tangent_world: vec4<f32>,
    @location(7) normal_world: vec3<f32>,
    @location(8) diff_deg: f32,
    @location(9) uv_base: vec2<f32>,
    // World-space bitangent: the object-space one moved by the model matrix, which keeps
    // its sign under a mirroring transform (cross(N, T) of the moved vectors would not).
    @location(10) bitangent_world: vec3<f32>,
};

fn transform_uv(uv: vec2<f32>, c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>) -> vec2<f32> {
    let m = mat3x3<f32>(c0.xyz, c1.xyz, c2.xyz);
    return (m * vec3<f32>(uv, 1.0)).xy;
}

fn common_out(position: vec3<f32>, normal: vec3<f32>, uv: vec2<f32>, uv_base: vec2<f32>) -> VsOut {
    var out: VsOut;
    let p_view = object.model_view * vec4<f32>(position, 1.0);
    out.clip = camera.proj * p_view;
    out.uv = uv;
    out.uv_base = uv_base;
    out.normal_view = normalize((object.normal_matrix * vec4<f32>(normal, 0.0)).xyz);
    out.eye_view = -p_view.xyz;
    out.normal_world = normalize((object.model_normal * vec4<f32>(normal, 0.0)).xyz);
    out.eye_tangent = vec3<f32>(0.0, 0.0, 1.0);
    out.tangent_view = vec3<f32>(1.0, 0.0, 0.0);
    out.bitangent_view = vec3<f32>(0.0, 1.0, 0.0);
    out.tangent_world = vec4<f32>(1.0, 0.0, 0.0, 1.0);
    out.bitangent_world = vec3<f32>(0.0, 1.0, 0.0);
    out.diff_deg = 0.0;
    return out;
}

// The assignment's 7.2: T, B, N to view space (T and B with the model-view matrix, N with
// the normal matrix), M' = transpose(TBN) built here, and the eye vector moved into
// tangent space.
fn with_frame(out_in: VsOut, tangent: vec3<f32>, bitangent: vec3<f32>, w: f32) -> VsOut {
    var out = out_in;
    let n = out.normal_view;
    // Gram-Schmidt in view space keeps the frame orthonormal under non-uniform scale, so
    // that transpose(TBN) below is its inverse: T against N, then B against N and T (B
    // keeps the side it had, which a mirroring transform flips along with the surface).
    let t_raw = (object.model_view * vec4<f32>(tangent, 0.0)).xyz;
    let t = normalize(t_raw - n * dot(n, t_raw));
    let b_raw = (object.model_view * vec4<f32>(bitangent, 0.0)).xyz;
    let b = normalize(b_raw - n * dot(n, b_raw) - t * dot(t, b_raw));
    // WGSL matrices are column-major: the rows of M' are T, B and N.
    let m_inv = transpose(mat3x3<f32>(t, b, n));
    out.eye_tangent = m_inv * out.eye_view;
    out.tangent_view = t;
    out.bitangent_view = b;
    let t_world = normalize((object.model * vec4<f32>(tangent, 0.0)).xyz);
    out.tangent_world = vec4<f32>(t_world, w);
    out.bitangent_world = normalize((object.model * vec4<f32>(bitangent, 0.0)).xyz);
    return out;
}

@vertex
fn vs_plain(v: PlainIn) -> VsOut {
    return common_out(v.position, v.normal, v.uv, v.uv_base);
}

@vertex
fn vs_tangent(v: TangentIn) -> VsOut {
    let out = common_out(v.position, v.normal, v.uv, v.uv_base);
    // glTF: bitangent = cross(N, T.xyz) * w, in object space.
    let b = cross(v.normal, v.tangent.xyz) * v.tangent.w;
    return with_frame(out, v.tangent.xyz, b, v.tangent.w);
}

// Reproduces the assignment's explicit bitangent attribute; renders the same image as
// vs_tangent wherever B = cross(N, T) * w.
@vertex
fn vs_explicit(v: ExplicitIn) -> VsOut {
    let out = common_out(v.position, v.normal, v.uv, v.uv_base);
    let w = select(-1.0, 1.0, dot(cross(v.normal, v.tangent.xyz), v.bitangent) >= 0.0);
    return with_frame(out, v.tangent.xyz, v.bitangent, w);
}

@vertex
fn vs_diff(v: DiffIn) -> VsOut {
    var out = common_out(v.position, v.normal, v.uv, v.uv_base);
    out.diff_deg = v.diff_deg;
    return out;
}

// The texel decoded from [0, 1] to [-1, 1], with the map's conventions applied.
fn decode_normal(uv: vec2<f32>) -> vec3<f32> {
    let muv = transform_uv(uv, material.normal_uv_0, material.normal_uv_1, material.normal_uv_2);
    let texel = textureSample(normal_texture, normal_sampler, muv).xyz;
    var n = texel * 2.0 - 1.0;
    if (material.flags & FLAG_FLIP_GREEN) != 0u {
        // DirectX maps store "green down".
        n.y = -n.y;
    }
    if (material.flags & FLAG_TWO_CHANNEL) != 0u {
        n.z = sqrt(max(0.0, 1.0 - n.x * n.x - n.y * n.y));
    }
    n = vec3<f32>(n.xy * material.normal_scale, n.z);
    return normalize(n);
}

fn base_color(uv: vec2<f32>) -> vec4<f32> {
    var c = material.base_color;
    if (material.flags & FLAG_BASE_TEXTURE) != 0u {
        let buv = transform_uv(uv, material.base_uv_0, material.base_uv_1, material.base_uv_2);
        c = c * textureSample(base_texture, base_sampler, buv);
    }
    return c;
}

fn lambert(n: vec3<f32>, e: vec3<f32>, uv_base: vec2<f32>) -> vec4<f32> {
    let c = base_color(uv_base);
    return vec4<f32>(c.rgb * max(dot(n, normalize(e)), 0.0), 1.0);
}

// -1 on the back faces of a double-sided material, where glTF lights the reversed normal
// (with T and B reversed as well, so the tangent frame stays the surface's); 1 elsewhere.
fn facing(front: bool) -> f32 {
    if !front && (material.flags & FLAG_DOUBLE_SIDED) != 0u {
        return -1.0;
    }
    return 1.0;
}

// The assignment: lighting in tangent space with the decoded texel. Reversing T, B and N
// reverses the eye vector's tangent-space coordinates.
@fragment
fn fs_lit_tangent(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let n = decode_normal(in.uv);
    return lambert(n, in.eye_tangent * facing(front), in.uv_base);
}

// The same shading with the texel moved to view space per fragment (TBN · n).
@fragment
fn fs_lit_world(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let n_ts = decode_normal(in.uv);
    let s = facing(front);
    let t = normalize(in.tangent_view) * s;
    let b = normalize(in.bitangent_view) * s;
    let nv = normalize(in.normal_view) * s;
    let n = normalize(mat3x3<f32>(t, b, nv) * n_ts);
    return lambert(n, in.eye_view, in.uv_base);
}

// Without normal mapping: the interpolated vertex normal.
@fragment
fn fs_plain(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return lambert(normalize(in.normal_view) * facing(front), in.eye_view, in.uv_base);
}

fn signed_color(v: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(v * 0.5 + 0.5, 1.0);
}

// Debug views of the frame (world space), chosen by material.view. The handedness view
// shows w as stored, on either side.
@fragment
fn fs_debug(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = facing(front);
    let n = normalize(in.normal_world) * s;
    let t = normalize(in.tangent_world.xyz) * s;
    let b = normalize(in.bitangent_world) * s;
    let w = in.tangent_world.w;
    switch material.view {
        case VIEW_TANGENT: {
            return signed_color(t);
        }
        case VIEW_BITANGENT: {
            return signed_color(b);
        }
        case VIEW_NORMAL: {
            return signed_color(n);
        }
        case VIEW_HANDEDNESS: {
            // Green where w = +1, red where w = -1.
            return select(vec4<f32>(0.85, 0.15, 0.1, 1.0), vec4<f32>(0.15, 0.75, 0.2, 1.0), w > 0.0);
        }
        case VIEW_UV: {
            let cells = floor(in.uv * 8.0);
            let checker = (i32(cells.x) + i32(cells.y)) & 1;
            let f = fract(in.uv);
            return vec4<f32>(f.x, f.y, select(0.25, 0.75, checker == 1), 1.0);
        }
        case VIEW_TEXEL_NORMAL: {
            return signed_color(decode_normal(in.uv));
        }
        case VIEW_SHADING_NORMAL, default: {
            let n_ts = decode_normal(in.uv);
            return signed_color(normalize(mat3x3<f32>(t, b, n) * n_ts));
        }
    }
}

// Difference between two tangent methods, degrees per vertex, as a heat map:
// black (0°) → red → yellow → white (diff_max_deg and above).
@fragment
fn fs_diff(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let x = clamp(in.diff_deg / max(material.diff_max_deg, 1e-6), 0.0, 1.0);
    let r = clamp(3.0 * x, 0.0, 1.0);
    let g = clamp(3.0 * x - 1.0, 0.0, 1.0);
    let b = clamp(3.0 * x - 2.0, 0.0, 1.0);
    let n = normalize(in.normal_view) * facing(front);
    let shade = 0.35 + 0.65 * max(dot(n, normalize(in.eye_view)), 0.0);
    return vec4<f32>(vec3<f32>(r, g, b) * shade + vec3<f32>(0.04) * (1.0 - x), 1.0);
}
