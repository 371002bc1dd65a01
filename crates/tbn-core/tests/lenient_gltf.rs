//! Valid glTF files that a strict reader refuses, and broken ones: each class of the
//! lenient loader's with a small fixture written by hand. Valid files load (with what was
//! passed over noted in `Scene::skipped`); broken ones give a typed error naming the file,
//! the object and the field.
#![allow(clippy::unwrap_used)] // a failure is the test failing

mod common;

use common::gltf::{load_json, scratch, write};
use glam::{Vec2, Vec3, Vec4};
use tbn_core::{ImageSource, LoadError, MeshError, Scene, TextureError, loaders};
use tbn_test_assets::gltf::Builder;
use tbn_test_assets::lenient::{self, TRIANGLE, positions_only, triangle};

fn positions(scene: &Scene) -> &[Vec3] {
    &scene.meshes[0].primitives[0].primitive.positions
}

/// The error's text, which must name what is at fault.
fn error_text(r: Result<Scene, LoadError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn accessors_without_a_buffer_view_read_as_zeros_and_sparse_values_go_on_top() {
    let scene = load_json("zeros_sparse", &lenient::zeros_and_sparse()).unwrap();
    assert_eq!(positions(&scene), &TRIANGLE.map(Vec3::from));
    let p = &scene.meshes[0].primitives[0].primitive;
    assert_eq!(p.uvs(0), Some(&[Vec2::ZERO; 3][..]));
}

#[test]
fn integers_written_as_floats_load() {
    let json = lenient::floats_for_ints();
    let scene = load_json("floats_for_ints", &json).unwrap();
    assert_eq!(positions(&scene), &TRIANGLE.map(Vec3::from));
    // A fraction is no index.
    let json = json.replace(r#""count":3.0"#, r#""count":2.5"#);
    let e = error_text(load_json("fraction", &json));
    assert!(
        e.contains("accessor 0 (POSITION): count must be a non-negative integer, not 2.5"),
        "{e}"
    );
}

#[test]
fn parts_tbn_does_not_use_are_noted_not_refused() {
    let json = lenient::unused_parts();
    let scene = load_json("unused_parts", &json).unwrap();
    assert_eq!(scene.meshes[0].primitives.len(), 1);
    let parts: Vec<&str> = scene.skipped.iter().map(|s| s.part.as_str()).collect();
    for expected in [
        "extension KHR_animation_pointer",
        "extension KHR_lights_punctual",
        "extension VENDOR_unknown",
        "1 animations",
        "1 skins",
        "1 cameras",
    ] {
        assert!(
            parts.contains(&expected),
            "{expected} missing from {parts:?}"
        );
    }
}

#[test]
fn buffers_nothing_reads_never_stop_a_file() {
    let json = lenient::unused_buffers();
    let scene = load_json("unused_buffers", &json).unwrap();
    assert_eq!(positions(&scene), &TRIANGLE.map(Vec3::from));
    // A view into the remote buffer is another matter: it names the buffer.
    let mut b2 = Builder::default();
    b2.more_buffers.push(lenient::REMOTE_BUFFER.into());
    b2.views.push(r#"{"buffer": 1, "byteLength": 36}"#.into());
    let position = b2.accessor(
        r#"{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}"#.into(),
    );
    let json = b2.json(&positions_only(position));
    match load_json("remote_read", &json) {
        Err(LoadError::Buffer {
            buffer: 1, message, ..
        }) => {
            assert!(message.contains("https://example.com/far.bin"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn buffer_data_longer_than_byte_length_loads() {
    let scene = load_json("longer", &lenient::longer_buffer()).unwrap();
    assert_eq!(positions(&scene), &TRIANGLE.map(Vec3::from));
}

#[test]
fn quantized_attributes_are_dequantized_as_khr_mesh_quantization_says() {
    let json = lenient::quantized();
    let scene = load_json("quantized", &json).unwrap();
    let prim = &scene.meshes[0].primitives[0].primitive;
    assert_eq!(
        prim.positions,
        [
            Vec3::ZERO,
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(0.0, 20.0, 0.0)
        ]
    );
    // The loader keeps what the file says (no renormalising): 127 → 1, −128 → −1 (clamped),
    // 64 → 64/127.
    assert_eq!(
        prim.normals,
        [Vec3::Z, -Vec3::Z, Vec3::new(64.0 / 127.0, 0.0, 1.0)]
    );
    let t = prim.tangents.as_ref().unwrap();
    assert_eq!(t[0], Vec4::new(1.0, 0.0, 0.0, 1.0));
    assert_eq!(t[1], Vec4::new(1.0, 0.0, 0.0, -1.0));
    assert_eq!(
        prim.uvs(0).unwrap(),
        [Vec2::ZERO, Vec2::X, Vec2::new(0.0, 32768.0 / 65535.0)]
    );
    assert_eq!(
        prim.uvs(1).unwrap(),
        [Vec2::ZERO, Vec2::new(3.0, 0.0), Vec2::new(0.0, -3.0)]
    );
    // A normal of unnormalised integers is no quantized normal.
    let json = json.replace(
        r#""componentType":5120,"count":3,"type":"VEC3","normalized":true"#,
        r#""componentType":5120,"count":3,"type":"VEC3","normalized":false"#,
    );
    match load_json("quantized_bad", &json) {
        Err(LoadError::Primitive {
            source: MeshError::UnsupportedAccessor { attribute, .. },
            ..
        }) => {
            assert_eq!(attribute, "NORMAL");
        }
        other => panic!("{other:?}"),
    }
}

#[cfg(feature = "meshopt")]
#[test]
fn meshopt_compressed_views_load_like_their_plain_data() {
    let expected = load_json("meshopt_plain", &lenient::quad_plain()).unwrap();
    let json = lenient::meshopt_compressed();
    let scene = load_json("meshopt", &json).unwrap();
    let got = &scene.meshes[0].primitives[0].primitive;
    let want = &expected.meshes[0].primitives[0].primitive;
    assert_eq!(got.positions, want.positions);
    assert_eq!(got.indices, want.indices);
    assert!(
        got.normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6),
        "{:?}",
        got.normals
    );
    // A broken stream names the view.
    let broken = json.replace(r#""mode":"TRIANGLES""#, r#""mode":"TRIANGLE_SOUP""#);
    let e = error_text(load_json("meshopt_bad", &broken));
    assert!(
        e.contains("bufferView 1: EXT_meshopt_compression: mode \"TRIANGLE_SOUP\""),
        "{e}"
    );
}

#[test]
fn a_texture_whose_image_comes_from_ext_texture_webp_loads_and_decodes() {
    let json = lenient::webp_texture();
    let scene = load_json("webp", &json).unwrap();
    let normal = scene.materials[0].normal_texture.expect("kept");
    let img = scene.images[normal.texture.image].decode().unwrap();
    assert_eq!((img.width(), img.height()), (2, 2));
}

#[test]
fn a_ktx2_only_texture_is_dropped_with_a_note_and_the_file_loads() {
    let json = lenient::ktx2_texture();
    let scene = load_json("ktx2", &json).unwrap();
    assert!(scene.materials[0].normal_texture.is_none());
    let note = scene
        .skipped
        .iter()
        .find(|s| s.part == "material 0 normalTexture")
        .expect("noted");
    assert!(note.reason.contains("KTX2"), "{}", note.reason);
    // A texture without any source at all: the same.
    let json = lenient::with_normal_texture("{}", r#"{"uri": "unused.png"}"#);
    let scene = load_json("no_source", &json).unwrap();
    assert!(scene.materials[0].normal_texture.is_none());
    // A remote image is not fetched: the image is unavailable, the texture dropped.
    let json = lenient::with_normal_texture(
        r#"{"source": 0}"#,
        r#"{"uri": "https://example.com/n.png"}"#,
    );
    let scene = load_json("remote_image", &json).unwrap();
    assert!(matches!(
        scene.images[0].source,
        ImageSource::Unavailable(_)
    ));
    assert!(scene.materials[0].normal_texture.is_none());
}

#[test]
fn a_file_that_requires_draco_is_refused_naming_the_extension() {
    let json = lenient::draco(true);
    let dir = scratch("draco");
    let path = write(&dir, "draco.gltf", &json);
    let e = loaders::load(&path).unwrap_err();
    assert!(
        matches!(&e, LoadError::UnsupportedExtension { extension, .. } if extension == "KHR_draco_mesh_compression")
    );
    let text = e.to_string();
    assert!(
        text.contains("draco.gltf") && text.contains("KHR_draco_mesh_compression"),
        "{text}"
    );
    // Used but not required, with uncompressed fallback data: the file loads.
    assert!(load_json("draco_used", &lenient::draco(false)).is_ok());
}

#[test]
fn broken_fields_are_named_with_their_object() {
    let (b, position) = triangle();
    let good = b.json(&positions_only(position));
    let cases = [
        (
            r#""componentType":5126"#,
            r#""componentType":5127"#,
            "accessor 0 (POSITION): componentType 5127 is not a glTF component type",
        ),
        (
            r#""type":"VEC3""#,
            r#""type":"VEC5""#,
            r#"accessor 0 (POSITION): type "VEC5" is not a glTF type"#,
        ),
        (
            r#""bufferView":0"#,
            r#""bufferView":7"#,
            "bufferView 7 does not exist",
        ),
        (
            r#""nodes": [{"mesh": 0}]"#,
            r#""nodes": [{"mesh": 3}]"#,
            "node 0: mesh 3 does not exist",
        ),
        (
            r#""nodes": [{"mesh": 0}]"#,
            r#""nodes": [{"mesh": 0, "scale": [1, 1]}]"#,
            "node 0: scale must be an array of 3 numbers",
        ),
        (
            r#""scenes": [{"nodes": [0]}]"#,
            r#""scenes": [{"nodes": [4]}]"#,
            "node 4 does not exist",
        ),
    ];
    for (from, to, expected) in cases {
        assert!(good.contains(from), "{from}");
        let e = error_text(load_json("broken", &good.replacen(from, to, 1)));
        assert!(e.contains(expected), "{to}: {e}");
        assert!(e.contains("broken.gltf"), "{e}");
    }
}

/// CRC-32 (IEEE), for a PNG chunk written by hand.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn a_png_that_claims_100000_squared_is_refused_without_allocating() {
    // A valid PNG signature and IHDR for 100000 × 100000 RGBA8 (40 GB decoded), no data.
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(13u32.to_be_bytes());
    png.extend(&ihdr);
    png.extend(crc32(&ihdr).to_be_bytes());
    png.extend(0u32.to_be_bytes());
    png.extend(b"IEND");
    png.extend(crc32(b"IEND").to_be_bytes());
    let image = tbn_core::Image {
        name: Some("huge.png".into()),
        source: ImageSource::Bytes {
            bytes: png.into(),
            mime_type: Some("image/png".into()),
        },
    };
    let started = std::time::Instant::now();
    match image.decode() {
        Err(TextureError::Decode { name, source }) => {
            assert_eq!(name, "huge.png");
            assert!(matches!(source, image::ImageError::Limits(_)), "{source}");
        }
        other => panic!("{other:?}"),
    }
    assert!(started.elapsed() < std::time::Duration::from_secs(2));
}

#[test]
fn every_broken_class_is_refused_naming_the_file_and_the_fault() {
    for case in lenient::broken() {
        let e = error_text(load_json(case.name, &case.json));
        assert!(
            e.contains(&format!("{}.gltf", case.name)),
            "{}: {e}",
            case.name
        );
        assert!(e.contains(case.names), "{}: {e}", case.name);
    }
}
