//! Valid glTF files that a strict reader refuses: one small document written by hand per
//! class of the lenient loader's. tbn-core's tests check what each loads as, tbn-render's
//! render each, and the fuzzers start from them.
//!
//! Every document is self-contained (its buffers and images are data URIs), so it can be
//! written anywhere and loaded.

use crate::gltf::{Builder, base64};

/// The triangle most fixtures draw: (0,0,0), (1,0,0), (0,1,0).
pub const TRIANGLE: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

/// A builder holding [`TRIANGLE`] as accessor 0 (POSITION), and that accessor.
pub fn triangle() -> (Builder, usize) {
    let mut b = Builder::default();
    let p = b.vec3(&TRIANGLE);
    (b, p)
}

/// A primitive of POSITION only.
pub fn positions_only(position: usize) -> String {
    format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#)
}

/// POSITION without a buffer view, its values for vertices 1 and 2 given sparse (vertex 0
/// stays at zero, so the positions are [`TRIANGLE`]), and TEXCOORD_0 with neither view nor
/// sparse: all zeros.
pub fn zeros_and_sparse() -> String {
    let mut b = Builder::default();
    let sparse_indices = b.view(&u16_bytes(&[1, 2]), None);
    let sparse_values = b.view(&Builder::floats(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]), None);
    let position = b.accessor(format!(
        r#"{{"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0],
            "sparse":{{"count":2,"indices":{{"bufferView":{sparse_indices},"componentType":5123}},
                       "values":{{"bufferView":{sparse_values}}}}}}}"#
    ));
    let uv = b.accessor(r#"{"componentType":5126,"count":3,"type":"VEC2"}"#.into());
    b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"TEXCOORD_0":{uv}}}}}"#
    ))
}

/// [`TRIANGLE`] with every integer of its accessor, view and primitive written as a JSON
/// float (`3.0` for `3`), as some exporters do; `"count":3.0` appears once.
pub fn floats_for_ints() -> String {
    let mut b = Builder::default();
    let view = b.view(&Builder::floats(&TRIANGLE.concat()), None);
    let position = b.accessor(format!(
        r#"{{"bufferView":{view}.0,"componentType":5126.0,"count":3.0,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}}"#
    ));
    b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position}.0}},"mode":4.0}}"#
    ))
}

/// [`TRIANGLE`] beside parts tbn does not draw: an animation whose channel targets a JSON
/// pointer (`KHR_animation_pointer`, no `target.node`), a skin, a camera, a punctual light
/// and an extension nobody knows.
pub fn unused_parts() -> String {
    let (mut b, position) = triangle();
    b.extra.push(
        r#""animations": [{"channels": [{"sampler": 0, "target": {"path": "pointer",
            "extensions": {"KHR_animation_pointer": {"pointer": "/materials/0/alpha"}}}}],
            "samplers": [{"input": 0, "output": 0}]}]"#
            .into(),
    );
    b.extra.push(r#""skins": [{"joints": [0]}]"#.into());
    b.extra.push(
        r#""cameras": [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0, "zfar": 1}}]"#
            .into(),
    );
    b.extra.push(
        r#""extensionsUsed": ["KHR_animation_pointer", "KHR_lights_punctual", "VENDOR_unknown"]"#
            .into(),
    );
    b.extra
        .push(r#""extensions": {"KHR_lights_punctual": {"lights": [{"type": "point"}]}}"#.into());
    b.json(&positions_only(position))
}

/// A remote buffer, as [`unused_buffers`] names it.
pub const REMOTE_BUFFER: &str = r#"{"byteLength": 64, "uri": "https://example.com/far.bin"}"#;

/// [`TRIANGLE`] beside buffers no accessor reads: one without `uri` (outside a GLB), a
/// remote one ([`REMOTE_BUFFER`]) and a meshopt fallback buffer without data.
pub fn unused_buffers() -> String {
    let (mut b, position) = triangle();
    b.more_buffers.push(r#"{"byteLength": 1024}"#.into());
    b.more_buffers.push(REMOTE_BUFFER.into());
    b.more_buffers.push(
        r#"{"byteLength": 64, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}"#
            .into(),
    );
    b.json(&positions_only(position))
}

/// [`TRIANGLE`] in a buffer whose data is 7 bytes longer than its `byteLength`.
pub fn longer_buffer() -> String {
    let (b, position) = triangle();
    let mut data = b.bin.clone();
    data.extend([0u8; 7]);
    let uri = format!("data:application/octet-stream;base64,{}", base64(&data));
    b.json_with_buffer_uri(&positions_only(position), &uri)
}

/// Little-endian bytes of 16-bit signed components.
pub fn i16_bytes(v: &[i16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Little-endian bytes of 16-bit unsigned components.
pub fn u16_bytes(v: &[u16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// `KHR_mesh_quantization` as gltfpack writes it, every attribute an integer type:
/// - POSITION: unnormalised UNSIGNED_SHORT, padded to 8-byte elements: (0,0,0), (10,0,0),
///   (0,20,0);
/// - NORMAL: normalised BYTE padded to 4 bytes: 127 → 1, −128 → −1 (clamped), 64 → 64/127;
///   that is +Z, −Z, (64/127, 0, 1);
/// - TANGENT: normalised SHORT: (1,0,0,1), (1,0,0,−1), (0,1,0,1);
/// - TEXCOORD_0: normalised UNSIGNED_SHORT: (0,0), (1,0), (0, 32768/65535);
/// - TEXCOORD_1: unnormalised BYTE padded to 4 bytes: (0,0), (3,0), (0,−3).
///
/// The NORMAL accessor's text is unique: `"componentType":5120,"count":3,"type":"VEC3","normalized":true`.
pub fn quantized() -> String {
    let mut b = Builder::default();
    let pos = b.view(&u16_bytes(&[0, 0, 0, 0, 10, 0, 0, 0, 0, 20, 0, 0]), Some(8));
    let nrm = b.view(&[0u8, 0, 127, 0, 0, 0, 128, 0, 64, 0, 127, 0], Some(4));
    let tan = b.view(
        &i16_bytes(&[32767, 0, 0, 32767, 32767, 0, 0, -32767, 0, 32767, 0, 32767]),
        None,
    );
    let uv0 = b.view(&u16_bytes(&[0, 0, 65535, 0, 0, 32768]), None);
    let uv1 = b.view(&[0u8, 0, 0, 0, 3, 0, 0, 0, 0, 253, 0, 0], Some(4));
    let acc = |b: &mut Builder, view: usize, ty: &str, comp: u32, normalized: bool| {
        b.accessor(format!(
            r#"{{"bufferView":{view},"componentType":{comp},"count":3,"type":"{ty}","normalized":{normalized},"min":[0,0,0],"max":[20,20,0]}}"#
        ))
    };
    let p = acc(&mut b, pos, "VEC3", 5123, false);
    let n = acc(&mut b, nrm, "VEC3", 5120, true);
    let t = acc(&mut b, tan, "VEC4", 5122, true);
    let u0 = acc(&mut b, uv0, "VEC2", 5123, true);
    let u1 = acc(&mut b, uv1, "VEC2", 5120, false);
    b.extra.push(
        r#""extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"]"#
            .into(),
    );
    b.json(&format!(
        r#"{{"attributes":{{"POSITION":{p},"NORMAL":{n},"TANGENT":{t},"TEXCOORD_0":{u0},"TEXCOORD_1":{u1}}}}}"#
    ))
}

/// The quad [`meshopt_compressed`] holds.
pub const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [0.0, 1.0, 0.0],
];

/// [`QUAD`]'s two triangles.
pub const QUAD_INDICES: [u32; 6] = [0, 1, 2, 0, 2, 3];

/// [`QUAD`] with +Z normals and [`QUAD_INDICES`], uncompressed.
pub fn quad_plain() -> String {
    let mut b = Builder::default();
    let p = b.vec3(&QUAD);
    let n = b.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let i = b.indices(&QUAD_INDICES.map(|i| i as u16));
    b.json(&format!(
        r#"{{"attributes":{{"POSITION":{p},"NORMAL":{n}}},"indices":{i}}}"#
    ))
}

/// [`quad_plain`] compressed with meshoptimizer as gltfpack `-cc` does
/// (`EXT_meshopt_compression`, required): positions with the vertex codec, normals as
/// octahedral BYTEs with the vertex codec and the OCTAHEDRAL filter, indices with the
/// index-buffer codec (mode `"TRIANGLES"`, which appears once). The views' own buffer is
/// the extension's fallback buffer, without data.
pub fn meshopt_compressed() -> String {
    // The crate's encoders cannot fail on these well-formed inputs.
    let vertices = meshopt::encode_vertex_buffer(&QUAD).unwrap_or_default();
    let tris = meshopt::encode_index_buffer(&QUAD_INDICES, QUAD.len()).unwrap_or_default();
    let normals: Vec<[i8; 4]> = meshopt::encode_filter_oct::<i8>(&[[0.0, 0.0, 1.0, 0.0]; 4], 8);
    let encoded_normals = meshopt::encode_vertex_buffer(&normals).unwrap_or_default();
    let mut b = Builder::default();
    let (vo, to, no) = (
        b.append(&vertices),
        b.append(&tris),
        b.append(&encoded_normals),
    );
    b.views = vec![
        format!(
            r#"{{"buffer":1,"byteLength":48,"byteStride":12,"extensions":{{"EXT_meshopt_compression":{{"buffer":0,"byteOffset":{vo},"byteLength":{},"byteStride":12,"count":4,"mode":"ATTRIBUTES"}}}}}}"#,
            vertices.len()
        ),
        format!(
            r#"{{"buffer":1,"byteLength":24,"extensions":{{"EXT_meshopt_compression":{{"buffer":0,"byteOffset":{to},"byteLength":{},"byteStride":4,"count":6,"mode":"TRIANGLES"}}}}}}"#,
            tris.len()
        ),
        format!(
            r#"{{"buffer":1,"byteLength":16,"byteStride":4,"extensions":{{"EXT_meshopt_compression":{{"buffer":0,"byteOffset":{no},"byteLength":{},"byteStride":4,"count":4,"mode":"ATTRIBUTES","filter":"OCTAHEDRAL"}}}}}}"#,
            encoded_normals.len()
        ),
    ];
    b.accessors = vec![
        r#"{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}"#.into(),
        r#"{"bufferView":1,"componentType":5125,"count":6,"type":"SCALAR"}"#.into(),
        r#"{"bufferView":2,"componentType":5120,"count":4,"type":"VEC3","normalized":true}"#.into(),
    ];
    b.more_buffers.push(
        r#"{"byteLength": 88, "extensions": {"EXT_meshopt_compression": {"fallback": true}}}"#
            .into(),
    );
    b.extra.push(
        r#""extensionsUsed": ["EXT_meshopt_compression", "KHR_mesh_quantization"], "extensionsRequired": ["EXT_meshopt_compression", "KHR_mesh_quantization"]"#
            .into(),
    );
    b.json(r#"{"attributes":{"POSITION":0,"NORMAL":2},"indices":1}"#)
}

/// A 2 × 2 lossless WebP image of the flat normal (128, 128, 255).
pub fn webp() -> Vec<u8> {
    webp_of([128, 128, 255, 255])
}

/// A 2 × 2 lossless WebP image of one colour.
pub fn webp_of(rgba: [u8; 4]) -> Vec<u8> {
    let img = image::RgbaImage::from_pixel(2, 2, image::Rgba(rgba));
    let mut out = Vec::new();
    // Encoding a well-formed 2 × 2 image into memory cannot fail.
    let _ = image::codecs::webp::WebPEncoder::new_lossless(&mut out).encode(
        img.as_raw(),
        2,
        2,
        image::ExtendedColorType::Rgba8,
    );
    out
}

/// The JSON of a texture whose image comes from `EXT_texture_webp` (no core `source`).
pub const WEBP_TEXTURE: &str = r#"{"extensions": {"EXT_texture_webp": {"source": 0}}}"#;

/// The JSON of an image: `bytes` as a WebP data URI.
pub fn webp_image(bytes: &[u8]) -> String {
    format!(r#"{{"uri": "data:image/webp;base64,{}"}}"#, base64(bytes))
}

/// [`TRIANGLE`] with UVs and material 0, whose normal texture is texture 0 = `texture`
/// (JSON) over image 0 = `image` (JSON).
pub fn with_normal_texture(texture: &str, image: &str) -> String {
    let (mut b, position) = triangle();
    let uv = b.vec2(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    b.extra.push(format!(r#""textures": [{texture}]"#));
    b.extra.push(format!(r#""images": [{image}]"#));
    b.extra
        .push(r#""materials": [{"normalTexture": {"index": 0}}]"#.into());
    b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"TEXCOORD_0":{uv}}},"material":0}}"#
    ))
}

/// A normal texture whose image comes from `EXT_texture_webp` (no core `source`).
pub fn webp_texture() -> String {
    with_normal_texture(WEBP_TEXTURE, &webp_image(&webp()))
}

/// A normal texture that only `KHR_texture_basisu` gives an image (KTX2), which tbn
/// cannot show: the texture is dropped with a note.
pub fn ktx2_texture() -> String {
    with_normal_texture(
        r#"{"extensions": {"KHR_texture_basisu": {"source": 0}}}"#,
        r#"{"uri": "normal.ktx2", "mimeType": "image/ktx2"}"#,
    )
}

/// [`TRIANGLE`] in a file that uses Draco (`KHR_draco_mesh_compression`) and, when
/// `required`, requires it.
pub fn draco(required: bool) -> String {
    let (mut b, position) = triangle();
    b.extra.push(if required {
        r#""extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"]"#.into()
    } else {
        r#""extensionsUsed": ["KHR_draco_mesh_compression"]"#.into()
    });
    b.json(&positions_only(position))
}

/// Every valid fixture, by name: each loads and renders.
pub fn valid() -> Vec<(&'static str, String)> {
    vec![
        ("zeros_and_sparse", zeros_and_sparse()),
        ("floats_for_ints", floats_for_ints()),
        ("unused_parts", unused_parts()),
        ("unused_buffers", unused_buffers()),
        ("longer_buffer", longer_buffer()),
        ("quantized", quantized()),
        ("meshopt_compressed", meshopt_compressed()),
        ("webp_texture", webp_texture()),
        ("ktx2_texture", ktx2_texture()),
        ("draco_used_not_required", draco(false)),
    ]
}

/// A broken file and what its error must name.
pub struct Broken {
    /// File stem.
    pub name: &'static str,
    /// The document.
    pub json: String,
    /// Text the error names (besides the file): the object and the field or extension.
    pub names: &'static str,
}

/// One broken file per class of refusal: a required geometry extension tbn cannot
/// decode, a field of the wrong kind, a reference to nothing, a buffer a mesh needs that
/// cannot be read, a broken compressed stream, a quantized type glTF does not allow.
pub fn broken() -> Vec<Broken> {
    let (b, position) = triangle();
    let good = b.json(&positions_only(position));
    let mut remote = Builder::default();
    remote.more_buffers.push(REMOTE_BUFFER.into());
    remote
        .views
        .push(r#"{"buffer": 1, "byteLength": 36}"#.into());
    let p = remote.accessor(
        r#"{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}"#
            .into(),
    );
    vec![
        Broken {
            name: "draco_required",
            json: draco(true),
            names: "KHR_draco_mesh_compression",
        },
        Broken {
            name: "bad_component_type",
            json: good.replacen(r#""componentType":5126"#, r#""componentType":5127"#, 1),
            names: "accessor 0 (POSITION): componentType 5127",
        },
        Broken {
            name: "missing_mesh",
            json: good.replacen(r#""nodes": [{"mesh": 0}]"#, r#""nodes": [{"mesh": 3}]"#, 1),
            names: "node 0: mesh 3 does not exist",
        },
        Broken {
            name: "remote_buffer_read",
            json: remote.json(&positions_only(p)),
            names: "https://example.com/far.bin",
        },
        Broken {
            name: "meshopt_bad_mode",
            json: meshopt_compressed()
                .replace(r#""mode":"TRIANGLES""#, r#""mode":"TRIANGLE_SOUP""#),
            names: "bufferView 1: EXT_meshopt_compression: mode \"TRIANGLE_SOUP\"",
        },
        Broken {
            name: "unnormalized_byte_normal",
            json: quantized().replace(
                r#""componentType":5120,"count":3,"type":"VEC3","normalized":true"#,
                r#""componentType":5120,"count":3,"type":"VEC3","normalized":false"#,
            ),
            names: "NORMAL",
        },
        Broken {
            name: "not_json",
            json: good[..good.len() / 2].to_owned(),
            names: "JSON",
        },
    ]
}
