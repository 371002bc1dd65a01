//! Loader tests: the shared real assets (skipped when absent) and hand-made bad inputs.

mod common;

use common::assets;
use common::gltf::{load_json, scratch, write};
use tbn_test_assets::gltf::{Builder, base64};

use std::fs;
use std::path::Path;

use glam::{Vec2, Vec3};
use proptest::prelude::*;
use tbn_core::loaders::{self, gltf as gltf_loader};
use tbn_core::{ImageSource, LoadError, MeshError, Primitive, Scene, SourceFormat, UvConvention};

// ---------------------------------------------------------------------------------------
// Helpers

fn load_asset(dir: &Path, relative: &str) -> Scene {
    let path = dir.join(relative);
    loaders::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn base64_helper() {
    assert_eq!(base64(b""), "");
    assert_eq!(base64(b"f"), "Zg==");
    assert_eq!(base64(b"fo"), "Zm8=");
    assert_eq!(base64(b"foo"), "Zm9v");
    assert_eq!(base64(b"foobar"), "Zm9vYmFy");
}

const QUAD: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [1.0, 1.0, 0.0],
];

/// The MeshError inside a LoadError::Primitive, checking it names mesh 0, `primitive`.
fn primitive_error(result: Result<Scene, LoadError>, primitive: usize) -> MeshError {
    match result {
        Err(LoadError::Primitive {
            mesh,
            primitive: p,
            source,
            ..
        }) => {
            assert_eq!((mesh, p), (0, primitive), "error names the wrong primitive");
            source
        }
        other => panic!("expected LoadError::Primitive, got {other:?}"),
    }
}

fn only_primitive(scene: &Scene) -> &Primitive {
    assert_eq!(scene.meshes.len(), 1);
    assert_eq!(scene.meshes[0].primitives.len(), 1);
    &scene.meshes[0].primitives[0].primitive
}

fn face_normal(p: &Primitive, t: usize) -> Vec3 {
    let [a, b, c] = [0, 1, 2].map(|k| p.positions[p.indices[3 * t + k] as usize]);
    (b - a).cross(c - a)
}

// ---------------------------------------------------------------------------------------
// Real assets

#[test]
fn normal_tangent_test_counts() {
    let Some(dir) = assets() else { return };
    for file in [
        "NormalTangentTest/glTF/NormalTangentTest.gltf",
        "NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
    ] {
        let scene = load_asset(&dir, file);
        let p = only_primitive(&scene);
        assert_eq!(p.vertex_count(), 3983, "{file}");
        assert_eq!(p.triangle_count(), 7774, "{file}");
        assert!(p.tangents.is_none(), "{file}");
        assert!(!p.normals_reconstructed, "{file}");
        assert_eq!(p.uv_sets.len(), 1, "{file}");
        assert_eq!(p.uv_convention, UvConvention::TopLeft);
        let material = scene.material_of(p).expect("material");
        assert!(material.normal_texture.is_some() && material.double_sided);
        assert_eq!(scene.instances.len(), 1);
        assert!(scene.skipped.is_empty());
    }
}

#[test]
fn normal_tangent_mirror_test_counts() {
    let Some(dir) = assets() else { return };
    for file in [
        "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf",
        "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
    ] {
        let scene = load_asset(&dir, file);
        let p = only_primitive(&scene);
        assert_eq!(p.vertex_count(), 2770, "{file}");
        assert_eq!(p.triangle_count(), 5240, "{file}");
        let tangents = p.tangents.as_ref().expect("TANGENT");
        assert_eq!(
            tangents.iter().filter(|t| t.w == -1.0).count(),
            80,
            "{file}"
        );
        assert_eq!(
            tangents.iter().filter(|t| t.w == 1.0).count(),
            2690,
            "{file}"
        );
    }
}

#[test]
fn gltf_and_glb_give_identical_primitives() {
    let Some(dir) = assets() else { return };
    for (gltf, glb) in [
        (
            "NormalTangentTest/glTF/NormalTangentTest.gltf",
            "NormalTangentTest/glTF-Binary/NormalTangentTest.glb",
        ),
        (
            "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf",
            "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
        ),
    ] {
        let a = load_asset(&dir, gltf);
        let b = load_asset(&dir, glb);
        assert_eq!(a.format, SourceFormat::Gltf);
        assert_eq!(b.format, SourceFormat::Glb);
        assert_eq!(a.meshes, b.meshes, "{gltf} vs {glb}");
        assert_eq!(a.materials.len(), b.materials.len());
        assert_eq!(a.images.len(), b.images.len());
        // The GLB embeds its images; they are the bytes of the .gltf's files.
        for (ia, ib) in a.images.iter().zip(&b.images) {
            assert!(matches!(ia.source, ImageSource::Path(_)));
            assert!(matches!(ib.source, ImageSource::Bytes { .. }));
        }
        assert_eq!(a.instances, b.instances);
    }
}

#[test]
fn glb_embedded_images_match_files() {
    let Some(dir) = assets() else { return };
    let a = load_asset(&dir, "NormalTangentTest/glTF/NormalTangentTest.gltf");
    let b = load_asset(&dir, "NormalTangentTest/glTF-Binary/NormalTangentTest.glb");
    for (ia, ib) in a.images.iter().zip(&b.images) {
        let from_file = ia.encoded_bytes().expect("image file");
        let ImageSource::Bytes { bytes, mime_type } = &ib.source else {
            panic!("GLB image is not embedded")
        };
        assert_eq!(mime_type.as_deref(), Some("image/png"));
        assert_eq!(&from_file[..], &bytes[..]);
    }
}

#[test]
fn anisotropy_strength_test_shared_accessors() {
    let Some(dir) = assets() else { return };
    let scene = load_asset(
        &dir,
        "AnisotropyStrengthTest/glTF/AnisotropyStrengthTest.gltf",
    );
    assert_eq!(scene.meshes.len(), 50);
    let first = &scene.meshes[0].primitives[0].primitive;
    for mesh in &scene.meshes[..49] {
        let p = &mesh.primitives[0].primitive;
        assert_eq!(p.vertex_count(), 1087);
        assert_eq!(p.triangle_count(), 1984);
        assert!(
            p.tangents
                .as_ref()
                .expect("TANGENT")
                .iter()
                .all(|t| t.w == -1.0)
        );
        assert_eq!(p.positions, first.positions);
    }
    let label = &scene.meshes[49];
    assert_eq!(label.name.as_deref(), Some("Label Mesh"));
    let p = &label.primitives[0].primitive;
    assert_eq!(p.vertex_count(), 48);
    assert_eq!(p.triangle_count(), 24);
    assert!(p.tangents.is_none());
    assert_eq!(scene.instances.len(), 50);
}

#[test]
fn avocado_and_water_bottle() {
    let Some(dir) = assets() else { return };
    for (file, vertices, triangles, negative_w) in [
        ("Avocado/glTF/Avocado.gltf", 406, 682, 0),
        ("WaterBottle/glTF/WaterBottle.gltf", 2549, 4510, 82),
    ] {
        let scene = load_asset(&dir, file);
        let p = only_primitive(&scene);
        assert_eq!(p.vertex_count(), vertices, "{file}");
        assert_eq!(p.triangle_count(), triangles, "{file}");
        let tangents = p.tangents.as_ref().expect("TANGENT");
        assert_eq!(tangents.iter().filter(|t| t.w < 0.0).count(), negative_w);
        let material = scene.material_of(p).expect("material");
        assert!(material.normal_texture.is_some(), "{file}");
    }
}

#[test]
fn texture_samplers_are_read_as_the_file_gives_them() {
    // TextureSettingsTest names its samplers by what they do; a texture without a sampler
    // (TextureCoordinateTest's `samplers: [{}]`) gets glTF's defaults: repeat, no filters.
    let Some(dir) = assets() else { return };
    let scene = load_asset(&dir, "TextureSettingsTest/glTF/TextureSettingsTest.gltf");
    let sampler = |material: &str| {
        scene
            .materials
            .iter()
            .find(|m| m.name.as_deref() == Some(material))
            .and_then(|m| m.base_color_texture)
            .map(|t| t.sampler)
            .unwrap_or_else(|| panic!("{material}"))
    };
    use tbn_core::{Filter, MinFilter, Sampler, WrapMode};
    let mirror_s = sampler("TextureMirrorMaterialS");
    assert_eq!(
        mirror_s,
        Sampler {
            wrap_s: WrapMode::MirroredRepeat,
            wrap_t: WrapMode::Repeat,
            mag_filter: Some(Filter::Linear),
            min_filter: Some(MinFilter::NearestMipmapLinear),
        }
    );
    assert_eq!(
        sampler("TextureClampMaterialT").wrap_t,
        WrapMode::ClampToEdge
    );
    assert_eq!(sampler("TextureClampMaterialT").wrap_s, WrapMode::Repeat);
    let scene = load_asset(
        &dir,
        "TextureCoordinateTest/glTF/TextureCoordinateTest.gltf",
    );
    let t = scene.materials[1].base_color_texture.expect("texture");
    assert_eq!(t.sampler, Sampler::default());
    assert_eq!(t.sampler.min(), MinFilter::LinearMipmapLinear);
}

#[test]
fn toy_car_texture_transform() {
    let Some(dir) = assets() else { return };
    let scene = load_asset(&dir, "ToyCar/glTF/ToyCar.gltf");
    let counts: Vec<(Option<&str>, usize, usize)> = scene
        .meshes
        .iter()
        .map(|m| {
            assert_eq!(m.primitives.len(), 1);
            let p = &m.primitives[0].primitive;
            (m.name.as_deref(), p.vertex_count(), p.triangle_count())
        })
        .collect();
    assert_eq!(
        counts,
        [
            (Some("ToyCar"), 66951, 88837),
            (Some("Fabric"), 8959, 17605),
            (Some("Glass"), 1519, 2494),
        ]
    );
    let total: usize = scene
        .primitives()
        .map(|(_, p)| p.primitive.triangle_count())
        .sum();
    assert_eq!(total, 108_936);

    let fabric = scene
        .material_of(&scene.meshes[1].primitives[0].primitive)
        .expect("Fabric material");
    assert_eq!(fabric.name.as_deref(), Some("Fabric"));
    let normal = fabric.normal_texture.expect("normal texture");
    let transform = normal.texture.transform.expect("KHR_texture_transform");
    assert_eq!(transform.scale, Vec2::splat(3.0));
    assert_eq!(transform.offset, Vec2::ZERO);
    assert_eq!(transform.rotation, 0.0);
    assert_eq!(normal.texture.uv_set(), 0);
    assert!(matches!(
        &scene.images[normal.texture.image].source,
        ImageSource::Path(p) if p.ends_with("Fabric_normal.png")
    ));

    let car = scene
        .material_of(&scene.meshes[0].primitives[0].primitive)
        .expect("material");
    assert!(
        car.normal_texture
            .expect("normal")
            .texture
            .transform
            .is_none()
    );
    assert!(scene.meshes[2].primitives[0].primitive.material.is_some());
    // Every mesh node carries a 0.0001 scale.
    let placed: Vec<usize> = scene.instances.iter().map(|i| i.mesh).collect();
    assert_eq!(placed, [0, 1, 2]);
    for instance in &scene.instances {
        let scale = instance.transform.to_scale_rotation_translation().0;
        assert!((scale - Vec3::splat(1e-4)).abs().max_element() < 1e-8);
    }
}

#[test]
fn box_with_spaces_uri_decoding() {
    let Some(dir) = assets() else { return };
    let scene = load_asset(&dir, "BoxWithSpaces/glTF/Box With Spaces.gltf");
    let p = only_primitive(&scene);
    assert_eq!((p.vertex_count(), p.triangle_count()), (24, 12));
    let material = scene.material_of(p).expect("material");
    let normal = material.normal_texture.expect("normal texture");
    let image = &scene.images[normal.texture.image];
    assert_eq!(image.name.as_deref(), Some("Normal Map"));
    match &image.source {
        ImageSource::Path(path) => {
            assert!(path.ends_with("Normal Map.png"), "{}", path.display());
            assert!(path.is_file(), "{} does not exist", path.display());
        }
        other => panic!("expected a path, got {other:?}"),
    }
}

#[test]
fn every_image_path_exists() {
    let Some(dir) = assets() else { return };
    // The GLB files embed their images: only the files that name image paths.
    for file in tbn_test_assets::FILES
        .iter()
        .filter(|f| !f.ends_with(".glb"))
    {
        let scene = load_asset(&dir, file);
        assert!(!scene.images.is_empty(), "{file}");
        for image in &scene.images {
            match &image.source {
                ImageSource::Path(path) => {
                    assert!(path.is_file(), "{file}: {} does not exist", path.display())
                }
                other => panic!("{file}: unexpected image source {other:?}"),
            }
        }
        // Every texture reference points at an image.
        for material in &scene.materials {
            for texture in material
                .base_color_texture
                .iter()
                .chain(material.normal_texture.as_ref().map(|n| &n.texture))
            {
                assert!(texture.image < scene.images.len(), "{file}");
            }
        }
        for instance in &scene.instances {
            assert!(instance.mesh < scene.meshes.len());
        }
        for (_, p) in scene.primitives() {
            p.primitive.validate().expect("valid primitive");
            assert!(p.primitive.first_non_finite().is_none());
        }
    }
}

#[test]
fn avocado_obj_bump_multiplier() {
    let Some(dir) = assets() else { return };
    let scene = load_asset(&dir, "AvocadoOBJ/avocado.obj");
    assert_eq!(scene.format, SourceFormat::Obj);
    let p = only_primitive(&scene);
    assert_eq!(p.triangle_count(), 682);
    assert_eq!(p.vertex_count(), 406);
    assert_eq!(p.uv_sets.len(), 1);
    assert_eq!(p.uv_convention, UvConvention::BottomLeft);
    assert!(!p.normals_reconstructed);
    assert!(p.tangents.is_none());
    let material = scene.material_of(p).expect("material");
    assert_eq!(material.name.as_deref(), Some("2256_Avocado_d"));
    let normal = material.normal_texture.expect("map_Bump");
    assert_eq!(normal.scale, 1.0);
    assert_eq!(normal.texture.tex_coord, 0);
    let ImageSource::Path(path) = &scene.images[normal.texture.image].source else {
        panic!("expected a path")
    };
    assert!(
        path.ends_with("AvocadoOBJ/Avocado_normal.png"),
        "{}",
        path.display()
    );
    assert!(path.is_file());
    let base = material.base_color_texture.expect("map_Kd");
    let ImageSource::Path(path) = &scene.images[base.image].source else {
        panic!("expected a path")
    };
    assert!(path.ends_with("Avocado_baseColor.png"));
    assert_eq!(scene.instances.len(), 1);
}

#[test]
fn avocado_obj_matches_gltf_geometry() {
    let Some(dir) = assets() else { return };
    let obj = load_asset(&dir, "AvocadoOBJ/avocado.obj");
    let gltf = load_asset(&dir, "Avocado/glTF/Avocado.gltf");
    let (o, g) = (only_primitive(&obj), only_primitive(&gltf));
    assert_eq!(o.triangle_count(), g.triangle_count());
    // Same bounding box: the positions are in the same frame.
    let bounds = |p: &Primitive| {
        p.positions
            .iter()
            .fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    };
    let ((lo_o, hi_o), (lo_g, hi_g)) = (bounds(o), bounds(g));
    assert!((lo_o - lo_g).abs().max_element() < 1e-4);
    assert!((hi_o - hi_g).abs().max_element() < 1e-4);
}

#[test]
fn learn_wgpu_cube() {
    let Some(dir) = assets() else { return };
    let scene = load_asset(&dir, "LearnWgpuCube/cube.obj");
    let p = only_primitive(&scene);
    assert_eq!(p.triangle_count(), 428);
    assert_eq!(p.vertex_count(), 277);
    let material = scene.material_of(p).expect("material");
    let normal = material.normal_texture.expect("map_Bump");
    assert_eq!(normal.scale, 1.0);
    let ImageSource::Path(path) = &scene.images[normal.texture.image].source else {
        panic!("expected a path")
    };
    assert!(path.ends_with("cube-normal.png") && path.is_file());
}

// ---------------------------------------------------------------------------------------
// Hand-made glTF

fn triangle_builder() -> (Builder, usize) {
    let mut b = Builder::default();
    let position = b.vec3(&QUAD[..3]);
    (b, position)
}

#[test]
fn missing_file_is_io() {
    let dir = scratch("missing");
    for name in ["nothing.gltf", "nothing.glb", "nothing.obj"] {
        let path = dir.join(name);
        match loaders::load(&path) {
            Err(LoadError::Io { path: p, .. }) => assert_eq!(p, path),
            other => panic!("{name}: expected Io, got {other:?}"),
        }
    }
}

#[test]
fn malformed_json_is_malformed_gltf() {
    for (name, json) in [
        ("truncated", r#"{"asset": {"version": "2.0"}, "meshes": ["#),
        ("not_json", "this is not JSON"),
        (
            "bad_reference",
            r#"{"asset":{"version":"2.0"},"nodes":[{"mesh":7}]}"#,
        ),
        (
            "position_index_past_accessors",
            r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":3}}]}]}"#,
        ),
    ] {
        match load_json(name, json) {
            Err(LoadError::MalformedGltf { path, .. }) => {
                assert!(path.ends_with(format!("{name}.gltf")))
            }
            other => panic!("{name}: expected MalformedGltf, got {other:?}"),
        }
    }
}

#[test]
fn malformed_glb_is_an_error() {
    let Some(dir) = assets() else { return };
    let bytes = fs::read(dir.join("NormalTangentTest/glTF-Binary/NormalTangentTest.glb"))
        .expect("read glb");
    for cut in [3, 12, 19, 20, 100, bytes.len() / 2, bytes.len() - 1] {
        let result = gltf_loader::load_slice(&bytes[..cut], None, Path::new("cut.glb"));
        assert!(result.is_err(), "truncated to {cut} bytes");
    }
    // A header that declares a length shorter than itself.
    let mut short = bytes.clone();
    short[8..12].copy_from_slice(&4u32.to_le_bytes());
    assert!(matches!(
        gltf_loader::load_slice(&short, None, Path::new("short.glb")),
        Err(LoadError::MalformedGltf { .. })
    ));
}

#[test]
fn data_uri_buffer_loads() {
    let (mut b, position) = triangle_builder();
    let uv = b.vec2(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"TEXCOORD_0":{uv}}}}}"#
    ));
    let scene = load_json("data_uri", &json).expect("loads");
    assert_eq!(scene.format, SourceFormat::Gltf);
    let p = only_primitive(&scene);
    assert_eq!(
        p.positions,
        QUAD[..3].iter().map(|&v| Vec3::from(v)).collect::<Vec<_>>()
    );
    assert_eq!(p.indices, [0, 1, 2]);
    assert_eq!(p.uvs(0), Some(&[Vec2::ZERO, Vec2::X, Vec2::Y][..]));
    assert!(p.normals_reconstructed);
    assert!(p.normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
    assert_eq!(scene.instances.len(), 1);
    assert_eq!(scene.meshes[0].name.as_deref(), Some("test"));
}

#[test]
fn gltf_without_normals_is_flat_shaded_and_ignores_its_tangents() {
    // glTF 2.0, "Meshes": without NORMAL, flat normals MUST be computed and TANGENT MUST
    // be ignored. A square folded along its diagonal 0–3: one half in z = 0, the other
    // lifted at vertex 2, so the shared vertices 0 and 3 get a normal from each face.
    let mut b = Builder::default();
    let position = b.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 1.0],
        [1.0, 1.0, 0.0],
    ]);
    let uv = b.vec2(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]);
    let tangent_bytes: Vec<u8> = [[1.0f32, 0.0, 0.0, 1.0]; 4]
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let view = b.view(&tangent_bytes, None);
    let tangent = b.accessor(format!(
        r#"{{"bufferView":{view},"componentType":5126,"count":4,"type":"VEC4"}}"#
    ));
    let indices = b.indices(&[0, 1, 3, 0, 3, 2]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"TEXCOORD_0":{uv},"TANGENT":{tangent}}},"indices":{indices}}}"#
    ));
    let scene = load_json("flat_normals", &json).expect("loads");
    let p = only_primitive(&scene);
    // One vertex per corner, each copying its source's position and UV.
    assert_eq!(p.vertex_count(), 6);
    assert_eq!(p.indices, [0, 1, 2, 3, 4, 5]);
    let source = [0usize, 1, 3, 0, 3, 2];
    for (k, &v) in source.iter().enumerate() {
        assert_eq!(p.positions[k], Vec3::from(QUAD_FOLDED[v]));
        assert_eq!(p.uvs(0).expect("uv")[k], Vec2::from(UV_FOLDED[v]));
    }
    // Face 0 lies in z = 0 (normal +Z); face 1 (0, 3, 2) has normal (1, -1, 1)/√3.
    assert_eq!(&p.normals[..3], &[Vec3::Z; 3]);
    let lifted = Vec3::new(1.0, -1.0, 1.0).normalize();
    assert!(p.normals[3..].iter().all(|n| (*n - lifted).length() < 1e-6));
    assert!(p.normals_reconstructed);
    assert_eq!(p.tangents, None);
    assert_eq!(scene.skipped.len(), 1);
    assert_eq!(scene.skipped[0].part, "mesh 0 primitive 0 TANGENT");
    assert!(scene.skipped[0].reason.contains("must be ignored"));
}

const QUAD_FOLDED: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 1.0],
    [1.0, 1.0, 0.0],
];
const UV_FOLDED: [[f32; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];

#[test]
fn load_slice_without_base_dir() {
    let (b, position) = triangle_builder();
    let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#));
    let scene = gltf_loader::load_slice(json.as_bytes(), None, Path::new("memory.gltf"))
        .expect("embedded buffers need no folder");
    assert_eq!(only_primitive(&scene).triangle_count(), 1);
    // An external buffer does.
    let json = b.json_with_buffer_uri(
        &format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#),
        "external.bin",
    );
    assert!(matches!(
        gltf_loader::load_slice(json.as_bytes(), None, Path::new("memory.gltf")),
        Err(LoadError::Buffer { buffer: 0, .. })
    ));
}

#[test]
fn external_buffer_with_percent_encoded_uri() {
    let dir = scratch("external");
    let (b, position) = triangle_builder();
    write(&dir, "my data.bin", &b.bin);
    let primitives = format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#);
    for uri in ["my%20data.bin", "my data.bin"] {
        let path = write(
            &dir,
            "external.gltf",
            b.json_with_buffer_uri(&primitives, uri),
        );
        let scene = loaders::load(&path).unwrap_or_else(|e| panic!("{uri}: {e}"));
        assert_eq!(only_primitive(&scene).vertex_count(), 3);
    }
}

#[test]
fn missing_bin_is_io_naming_it() {
    let dir = scratch("missing_bin");
    let (b, position) = triangle_builder();
    let json = b.json_with_buffer_uri(
        &format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#),
        "missing.bin",
    );
    let path = write(&dir, "missing_bin.gltf", json);
    match loaders::load(&path) {
        Err(LoadError::Io { path, .. }) => assert_eq!(path, dir.join("missing.bin")),
        other => panic!("expected Io naming missing.bin, got {other:?}"),
    }
}

#[test]
fn short_buffer_is_a_buffer_error() {
    let (b, position) = triangle_builder();
    let json = b
        .json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#))
        .replace(r#""byteLength": 36"#, r#""byteLength": 40"#);
    assert!(json.contains(r#""byteLength": 40"#));
    assert!(matches!(
        load_json("short_buffer", &json),
        Err(LoadError::Buffer { buffer: 0, .. })
    ));
}

#[test]
fn accessor_past_the_buffer() {
    let (mut b, _) = triangle_builder();
    // Accessor 1 claims 4 vertices in a view of 3.
    let position = b.accessor(
        r#"{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}"#.into(),
    );
    let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#));
    match primitive_error(load_json("past_buffer", &json), 0) {
        MeshError::AccessorOutOfBounds {
            attribute,
            accessor,
            needed,
            available,
        } => {
            assert_eq!((attribute.as_str(), accessor), ("POSITION", 1));
            assert_eq!((needed, available), (48, 36));
        }
        other => panic!("expected AccessorOutOfBounds, got {other:?}"),
    }
}

#[test]
fn huge_accessor_count_is_refused_without_allocating() {
    let (mut b, _) = triangle_builder();
    let position = b.accessor(
        r#"{"bufferView":0,"componentType":5126,"count":4000000000,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}"#.into(),
    );
    let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#));
    assert!(matches!(
        primitive_error(load_json("huge", &json), 0),
        MeshError::AccessorOutOfBounds { accessor: 1, .. }
    ));

    // Sparse storage without a base view is bounded by nothing but the count.
    let (mut b, _) = triangle_builder();
    let sparse_indices = b.view(&0u16.to_le_bytes(), None);
    let sparse_values = b.view(&Builder::floats(&[1.0, 2.0, 3.0]), None);
    let position = b.accessor(format!(
        r#"{{"componentType":5126,"count":4000000000,"type":"VEC3","min":[0,0,0],"max":[1,1,1],
            "sparse":{{"count":1,"indices":{{"bufferView":{sparse_indices},"componentType":5123}},
            "values":{{"bufferView":{sparse_values}}}}}}}"#
    ));
    let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#));
    assert!(matches!(
        primitive_error(load_json("huge_sparse", &json), 0),
        MeshError::TooLarge {
            count: 4_000_000_000,
            ..
        }
    ));
}

#[test]
fn zero_count_and_bad_stride_are_unsupported() {
    let (mut b, _) = triangle_builder();
    let empty = b.accessor(
        r#"{"bufferView":0,"componentType":5126,"count":0,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}"#.into(),
    );
    let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{empty}}}}}"#));
    assert!(matches!(
        primitive_error(load_json("zero_count", &json), 0),
        MeshError::UnsupportedAccessor { accessor: 1, .. }
    ));

    let mut b = Builder::default();
    let flat: Vec<f32> = QUAD[..3].iter().flatten().copied().collect();
    let view = b.view(&Builder::floats(&flat), Some(4));
    let position = b.accessor(format!(
        r#"{{"bufferView":{view},"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,1]}}"#
    ));
    let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#));
    assert!(matches!(
        primitive_error(load_json("small_stride", &json), 0),
        MeshError::UnsupportedAccessor { accessor: 0, .. }
    ));
}

#[test]
fn wrong_types_are_unsupported() {
    let (mut b, position) = triangle_builder();
    let uv3 = b.vec3(&QUAD[..3]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"TEXCOORD_0":{uv3}}}}}"#
    ));
    match primitive_error(load_json("uv_vec3", &json), 0) {
        MeshError::UnsupportedAccessor { attribute, .. } => assert_eq!(attribute, "TEXCOORD_0"),
        other => panic!("expected UnsupportedAccessor, got {other:?}"),
    }
    let (mut b, position) = triangle_builder();
    let float_indices = b.vec2(&[[0.0, 1.0]]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position}}},"indices":{float_indices}}}"#
    ));
    match primitive_error(load_json("float_indices", &json), 0) {
        MeshError::UnsupportedAccessor { attribute, .. } => assert_eq!(attribute, "indices"),
        other => panic!("expected UnsupportedAccessor, got {other:?}"),
    }
}

#[test]
fn missing_position_is_reported() {
    let (mut b, _) = triangle_builder();
    let normal = b.vec3(&[[0.0, 0.0, 1.0]; 3]);
    let json = b.json(&format!(r#"{{"attributes":{{"NORMAL":{normal}}}}}"#));
    // glTF validation already requires POSITION.
    assert!(load_json("no_position", &json).is_err());
}

#[test]
fn index_past_vertex_count() {
    let (mut b, position) = triangle_builder();
    let indices = b.indices(&[0, 1, 3]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position}}},"indices":{indices}}}"#
    ));
    assert_eq!(
        primitive_error(load_json("index_range", &json), 0),
        MeshError::IndexOutOfRange {
            position: 2,
            index: 3,
            vertex_count: 3
        }
    );
}

#[test]
fn nan_position_is_non_finite() {
    let mut b = Builder::default();
    let position = b.vec3(&[[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#));
    assert_eq!(
        primitive_error(load_json("nan", &json), 0),
        MeshError::NonFinite {
            attribute: "POSITION".into(),
            index: 1
        }
    );
}

#[test]
fn normal_count_differs_from_position_count() {
    let (mut b, position) = triangle_builder();
    let normal = b.vec3(&[[0.0, 0.0, 1.0]; 2]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"NORMAL":{normal}}}}}"#
    ));
    assert_eq!(
        primitive_error(load_json("normal_count", &json), 0),
        MeshError::AttributeCount {
            attribute: "NORMAL".into(),
            count: 2,
            expected: 3
        }
    );
}

#[test]
fn triangle_strip_keeps_winding() {
    let mut b = Builder::default();
    let position = b.vec3(&QUAD);
    // With NORMAL, so the index list is kept (without, the corners are split flat).
    let normal = b.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"NORMAL":{normal}}},"mode":5}}"#
    ));
    let scene = load_json("strip", &json).expect("loads");
    let p = only_primitive(&scene);
    assert_eq!(p.triangle_count(), 2);
    // glTF: triangle i is (v[i], v[i + 1 + i % 2], v[i + 2 - i % 2]).
    assert_eq!(p.indices, [0, 1, 2, 1, 3, 2]);
    // A flat strip in the xy plane: both triangles face +z, like the first.
    for t in 0..2 {
        assert!(face_normal(p, t).z > 0.0, "triangle {t}");
    }
}

#[test]
fn triangle_fan_becomes_a_list() {
    let mut b = Builder::default();
    let position = b.vec3(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ]);
    let normal = b.vec3(&[[0.0, 0.0, 1.0]; 4]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"NORMAL":{normal}}},"mode":6}}"#
    ));
    let scene = load_json("fan", &json).expect("loads");
    let p = only_primitive(&scene);
    assert_eq!(p.indices, [0, 1, 2, 0, 2, 3]);
    for t in 0..2 {
        assert!(face_normal(p, t).z > 0.0, "triangle {t}");
    }
}

#[test]
fn lines_are_skipped_and_reported() {
    let (b, position) = triangle_builder();
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position}}},"mode":1}},
           {{"attributes":{{"POSITION":{position}}}}},
           {{"attributes":{{"POSITION":{position}}},"mode":0}}"#
    ));
    let scene = load_json("lines", &json).expect("loads");
    let mesh = &scene.meshes[0];
    assert_eq!(mesh.primitives.len(), 1);
    assert_eq!(
        mesh.primitives[0].index, 1,
        "keeps the primitive's index in the file"
    );
    assert_eq!(scene.skipped.len(), 2);
    assert_eq!(scene.skipped[0].part, "mesh 0 primitive 0");
    assert!(
        scene.skipped[0].reason.contains("LINES"),
        "{}",
        scene.skipped[0].reason
    );
    assert_eq!(scene.skipped[1].part, "mesh 0 primitive 2");
    assert!(scene.skipped[1].reason.contains("POINTS"));
}

#[test]
fn second_primitive_errors_name_it() {
    let (mut b, position) = triangle_builder();
    let indices = b.indices(&[0, 1, 9]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position}}}}},
           {{"attributes":{{"POSITION":{position}}},"indices":{indices}}}"#
    ));
    assert!(matches!(
        primitive_error(load_json("second", &json), 1),
        MeshError::IndexOutOfRange { index: 9, .. }
    ));
}

#[test]
fn normalized_texcoords_and_sparse_positions() {
    // Three vertices, zero but for vertices 1 and 2, which sparse storage gives.
    let mut b = Builder::default();
    b.vec3(&[[0.0; 3]; 3]);
    let uv_view = b.view(&[0, 0, 0, 0, 255, 0, 0, 0, 0, 255, 0, 0], Some(4));
    let uv = b.accessor(format!(
        r#"{{"bufferView":{uv_view},"componentType":5121,"normalized":true,"count":3,"type":"VEC2"}}"#
    ));
    let short_uv = b.accessor(format!(
        r#"{{"bufferView":{uv_view},"componentType":5121,"normalized":true,"count":4,"type":"VEC2"}}"#
    ));
    let sparse = |b: &mut Builder, indices: [u16; 2]| {
        let sparse_indices = b.view(&indices.map(u16::to_le_bytes).concat(), None);
        let sparse_values = b.view(&Builder::floats(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]), None);
        b.accessor(format!(
            r#"{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,1],
                "sparse":{{"count":2,"indices":{{"bufferView":{sparse_indices},"componentType":5123}},
                "values":{{"bufferView":{sparse_values}}}}}}}"#
        ))
    };
    let position = sparse(&mut b, [1, 2]);
    let unordered = sparse(&mut b, [2, 1]);
    let past_count = sparse(&mut b, [1, 3]);

    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"TEXCOORD_0":{uv}}}}}"#
    ));
    let scene = load_json("sparse", &json).expect("loads");
    let p = only_primitive(&scene);
    assert_eq!(p.positions, [Vec3::ZERO, Vec3::X, Vec3::Y]);
    assert_eq!(p.uvs(0), Some(&[Vec2::ZERO, Vec2::X, Vec2::Y][..]));

    // Four elements at stride 4 need 14 bytes of a 12-byte view.
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"TEXCOORD_0":{short_uv}}}}}"#
    ));
    assert!(matches!(
        primitive_error(load_json("sparse_short_uv", &json), 0),
        MeshError::AccessorOutOfBounds { attribute, needed: 14, available: 12, .. }
            if attribute == "TEXCOORD_0"
    ));

    for (name, accessor) in [
        ("sparse_unordered", unordered),
        ("sparse_past_count", past_count),
    ] {
        let json = b.json(&format!(r#"{{"attributes":{{"POSITION":{accessor}}}}}"#));
        assert!(
            matches!(
                primitive_error(load_json(name, &json), 0),
                MeshError::UnsupportedAccessor { attribute, .. } if attribute == "POSITION"
            ),
            "{name}"
        );
    }
}

#[test]
fn materials_images_and_node_transforms() {
    let (b, position) = triangle_builder();
    let json = b
        .json(&format!(
            r#"{{"attributes":{{"POSITION":{position}}},"material":0}}"#
        ))
        .replacen(
            r#""scene": 0,"#,
            r#""scene": 0,
  "materials": [{"name": "m", "doubleSided": true,
    "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1, 1], "baseColorTexture": {"index": 1}},
    "normalTexture": {"index": 0, "scale": 0.5, "texCoord": 0,
      "extensions": {"KHR_texture_transform": {"offset": [0.5, 0], "rotation": 1.5, "texCoord": 1}}}}],
  "textures": [{"source": 1}, {"source": 0}],
  "images": [{"uri": "sub%20dir/base.png"}, {"name": "n", "uri": "data:image/png;base64,iVBORw=="}],
  "extensionsUsed": ["KHR_texture_transform"],"#,
            1,
        )
        .replace(
            r#""nodes": [{"mesh": 0}]"#,
            r#""nodes": [{"children": [1], "translation": [1, 2, 3]}, {"mesh": 0, "scale": [2, 2, 2]}]"#,
        );
    let dir = scratch("materials");
    let path = write(&dir, "materials.gltf", json);
    let scene = loaders::load(&path).expect("loads");
    let material = scene.material_of(only_primitive(&scene)).expect("material");
    assert_eq!(material.name.as_deref(), Some("m"));
    assert!(material.double_sided);
    assert_eq!(material.base_color_factor.to_array(), [0.5, 0.25, 1.0, 1.0]);
    assert_eq!(material.base_color_texture.expect("base").image, 0);
    let normal = material.normal_texture.expect("normal");
    assert_eq!(normal.scale, 0.5);
    assert_eq!(normal.texture.image, 1);
    let t = normal.texture.transform.expect("transform");
    assert_eq!(
        (t.offset, t.rotation, t.scale),
        (Vec2::new(0.5, 0.0), 1.5, Vec2::ONE)
    );
    assert_eq!(normal.texture.uv_set(), 1);
    assert_eq!(
        scene.images[0].source,
        ImageSource::Path(dir.join("sub dir/base.png"))
    );
    assert!(matches!(
        &scene.images[1].source,
        ImageSource::Bytes { bytes, mime_type } if bytes[..4] == [0x89, b'P', b'N', b'G'] && mime_type.as_deref() == Some("image/png")
    ));
    assert_eq!(scene.images[1].name.as_deref(), Some("n"));
    assert_eq!(scene.images[0].name.as_deref(), Some("sub%20dir/base.png"));
    assert_eq!(scene.instances.len(), 1);
    let m = scene.instances[0].transform;
    assert_eq!(m.transform_point3(Vec3::ONE), Vec3::new(3.0, 4.0, 5.0));
}

#[test]
fn node_cycles_do_not_hang() {
    let (b, position) = triangle_builder();
    let json = b
        .json(&format!(r#"{{"attributes":{{"POSITION":{position}}}}}"#))
        .replace(
            r#""nodes": [{"mesh": 0}]"#,
            r#""nodes": [{"mesh": 0, "children": [1]}, {"mesh": 0, "children": [0]}]"#,
        );
    match load_json("cycle", &json) {
        Ok(scene) => assert!(scene.instances.len() <= 2),
        Err(e) => assert!(matches!(e, LoadError::MalformedGltf { .. }), "{e}"),
    }
}

#[test]
fn custom_attributes_are_ignored() {
    let (mut b, position) = triangle_builder();
    let extra = b.vec2(&[[0.0; 2]; 3]);
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"_BATCHID":{extra}}}}}"#
    ));
    let scene = load_json("custom_attribute", &json).expect("loads");
    assert!(only_primitive(&scene).uv_sets.is_empty());
}

// ---------------------------------------------------------------------------------------
// Hand-made OBJ

const OBJ_TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n";

#[test]
fn obj_nan_is_non_finite() {
    let dir = scratch("obj_nan");
    let path = write(&dir, "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    assert_eq!(
        primitive_error(loaders::load(&path), 0),
        MeshError::NonFinite {
            attribute: "POSITION".into(),
            index: 1
        }
    );
}

#[test]
fn obj_without_normals_gets_reconstructed_normals() {
    let dir = scratch("obj_no_normals");
    let path = write(&dir, "plain.obj", format!("{OBJ_TRIANGLE}f 1/1 2/2 3/3\n"));
    let scene = loaders::load(&path).expect("loads");
    let p = only_primitive(&scene);
    assert!(p.normals_reconstructed);
    assert!(p.normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
    assert_eq!(p.uvs(0), Some(&[Vec2::ZERO, Vec2::X, Vec2::Y][..]));
    assert_eq!(p.uv_convention, UvConvention::BottomLeft);
    assert!(scene.materials.is_empty() && scene.images.is_empty());
}

#[test]
fn obj_two_objects_give_two_meshes() {
    let dir = scratch("obj_two");
    let path = write(
        &dir,
        "two.obj",
        "o first\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\no second\nf 2 4 3\nf 1 2 4 3\n",
    );
    let scene = loaders::load(&path).expect("loads");
    let names: Vec<_> = scene.meshes.iter().map(|m| m.name.as_deref()).collect();
    assert_eq!(names, [Some("first"), Some("second")]);
    assert_eq!(scene.meshes[0].primitives[0].primitive.triangle_count(), 1);
    // The quad is triangulated.
    assert_eq!(scene.meshes[1].primitives[0].primitive.triangle_count(), 3);
    assert_eq!(scene.instances.len(), 2);
    assert!(
        scene
            .instances
            .iter()
            .all(|i| i.transform == glam::Mat4::IDENTITY)
    );
}

#[test]
fn obj_objects_without_triangles_give_no_mesh() {
    let dir = scratch("obj_empty");
    // tobj ends a model at each material change, leaving an empty one after the last.
    let path = write(
        &dir,
        "trailing.obj",
        format!("{OBJ_TRIANGLE}f 1 2 3\nusemtl x\n"),
    );
    let scene = loaders::load(&path).expect("loads");
    assert_eq!(scene.meshes.len(), 1);
    assert_eq!(scene.instances.len(), 1);
    // Points and lines are ignored.
    let path = write(&dir, "lines.obj", format!("{OBJ_TRIANGLE}l 1 2\np 3\n"));
    let scene = loaders::load(&path).expect("loads");
    assert!(scene.meshes.is_empty() && scene.instances.is_empty());
}

#[test]
fn obj_bump_options_and_spaces() {
    let dir = scratch("obj_mtl");
    write(
        &dir,
        "scene.mtl",
        "newmtl skin\nKd 0.5 0.5 0.5\nd 0.75\nmap_Kd -s 2 2 1 my colour.png\n\
         map_Bump -bm 0.5 -clamp on my normal.png\n\
         newmtl pbr\nnorm -bm 2 my normal.png\n",
    );
    write(&dir, "my normal.png", b"not really a png");
    let path = write(
        &dir,
        "scene.obj",
        format!(
            "mtllib scene.mtl\n{OBJ_TRIANGLE}usemtl skin\nf 1/1 2/2 3/3\no other\nusemtl pbr\nf 1/1 3/3 2/2\n"
        ),
    );
    let scene = loaders::load(&path).expect("loads");
    assert_eq!(scene.materials.len(), 2);
    let skin = &scene.materials[0];
    assert_eq!(skin.name.as_deref(), Some("skin"));
    assert_eq!(skin.base_color_factor.to_array(), [0.5, 0.5, 0.5, 0.75]);
    let normal = skin.normal_texture.expect("map_Bump");
    assert_eq!(normal.scale, 0.5);
    assert_eq!(
        scene.images[normal.texture.image].source,
        ImageSource::Path(dir.join("my normal.png"))
    );
    assert_eq!(
        scene.images[skin.base_color_texture.expect("map_Kd").image].source,
        ImageSource::Path(dir.join("my colour.png"))
    );
    let pbr = scene.materials[1].normal_texture.expect("norm");
    assert_eq!(pbr.scale, 2.0);
    assert_eq!(
        pbr.texture.image, normal.texture.image,
        "images are deduplicated"
    );
    assert_eq!(scene.images.len(), 2);
    let materials: Vec<_> = scene
        .primitives()
        .map(|(_, p)| p.primitive.material)
        .collect();
    assert_eq!(materials, [Some(0), Some(1)]);
}

#[test]
fn obj_missing_mtl_loads_without_materials() {
    let dir = scratch("obj_missing_mtl");
    let path = write(
        &dir,
        "scene.obj",
        format!("mtllib nowhere.mtl\n{OBJ_TRIANGLE}usemtl skin\nf 1 2 3\n"),
    );
    let scene = loaders::load(&path).expect("loads");
    assert!(scene.materials.is_empty());
    assert_eq!(only_primitive(&scene).material, None);
}

#[test]
fn obj_broken_mtl_is_an_error_naming_it() {
    let dir = scratch("obj_broken_mtl");
    for (i, mtl) in [
        "newmtl a\nKd 1\n",
        "newmtl a\nNs many\n",
        "newmtl a\nmap_Bump -bm\n",
    ]
    .into_iter()
    .enumerate()
    {
        write(&dir, "broken.mtl", mtl);
        let path = write(
            &dir,
            "scene.obj",
            format!("mtllib broken.mtl\n{OBJ_TRIANGLE}usemtl a\nf 1 2 3\n"),
        );
        match loaders::load(&path) {
            Err(LoadError::MalformedObj { path, .. }) => {
                assert!(path.ends_with("broken.mtl"), "case {i}: {}", path.display());
            }
            other => panic!("case {i}: expected MalformedObj, got {other:?}"),
        }
    }
}

#[test]
fn obj_malformed_faces_are_errors() {
    let dir = scratch("obj_faces");
    for (i, obj) in [
        "v 0 0 0\nf 1 2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-7 2/1 3/1\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n",
        "v 0 0\n",
    ]
    .into_iter()
    .enumerate()
    {
        let path = write(&dir, &format!("bad{i}.obj"), obj);
        assert!(
            matches!(loaders::load(&path), Err(LoadError::MalformedObj { .. })),
            "case {i}"
        );
    }
}

#[test]
fn obj_partial_normals_are_a_count_error() {
    let dir = scratch("obj_partial");
    let path = write(
        &dir,
        "partial.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2 4 3\n",
    );
    assert!(matches!(
        primitive_error(loaders::load(&path), 0),
        MeshError::AttributeCount { attribute, count: 3, expected: 6 } if attribute == "NORMAL"
    ));
}

#[test]
fn unsupported_extension_is_refused() {
    let dir = scratch("ext");
    let path = write(&dir, "mesh.ply", "ply\n");
    assert!(matches!(
        loaders::load(&path),
        Err(LoadError::UnsupportedFormat { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// Fuzzing: malformed input gives an error or a valid scene, never a panic

/// Checks what a loader returned: an error, or primitives that keep every invariant.
fn check_outcome(result: Result<Scene, LoadError>) -> Result<(), TestCaseError> {
    if let Ok(scene) = result {
        for (_, p) in scene.primitives() {
            prop_assert!(p.primitive.validate().is_ok());
            prop_assert!(p.primitive.first_non_finite().is_none());
            prop_assert_eq!(p.primitive.normals.len(), p.primitive.vertex_count());
        }
    }
    Ok(())
}

const SEMANTICS: [&str; 5] = ["POSITION", "NORMAL", "TANGENT", "TEXCOORD_0", "indices"];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// One accessor with arbitrary fields, used as one attribute of a triangle.
    #[test]
    fn fuzzed_accessor_never_panics(
        data in prop::collection::vec(any::<u8>(), 0..200),
        view_offset in 0u64..100,
        view_length in 0u64..200,
        stride in prop_oneof![Just(None), (0u64..64).prop_map(Some)],
        accessor_offset in prop_oneof![Just(None), (0u64..64).prop_map(Some)],
        count in prop_oneof![0u64..16, Just(u64::from(u32::MAX)), Just(4_000_000_000u64), Just(1u64 << 40)],
        component in prop::sample::select(vec![5120u32, 5121, 5122, 5123, 5125, 5126, 7]),
        ty in prop::sample::select(vec!["SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT4", "X"]),
        normalized in any::<bool>(),
        well_typed in prop::bool::weighted(0.8),
        semantic in 0usize..5,
        mode in prop_oneof![4 => Just(4u32), 1 => 0u32..8],
        sparse in prop::bool::weighted(0.3),
        declared_length in prop_oneof![4 => Just(None), 1 => (0u64..200).prop_map(Some)],
    ) {
        // Mostly the type the attribute needs, so the bounds checks get exercised.
        let (component, ty, normalized) = if well_typed {
            match (SEMANTICS[semantic], component % 3) {
                ("POSITION" | "NORMAL", _) => (5126, "VEC3", false),
                ("TANGENT", _) => (5126, "VEC4", false),
                ("TEXCOORD_0", 0) => (5126, "VEC2", false),
                ("TEXCOORD_0", 1) => (5121, "VEC2", true),
                ("TEXCOORD_0", _) => (5123, "VEC2", true),
                (_, 0) => (5121, "SCALAR", false),
                (_, 1) => (5123, "SCALAR", false),
                _ => (5125, "SCALAR", false),
            }
        } else {
            (component, ty, normalized)
        };
        let mut b = Builder::default();
        let position = b.vec3(&QUAD[..3]);
        b.bin.extend_from_slice(&data);
        let stride = stride.map_or(String::new(), |s| format!(r#","byteStride":{s}"#));
        b.views.push(format!(
            r#"{{"buffer":0,"byteOffset":{},"byteLength":{view_length}{stride}}}"#,
            36 + view_offset
        ));
        let offset = accessor_offset.map_or(String::new(), |o| format!(r#","byteOffset":{o}"#));
        let sparse = if sparse {
            r#","sparse":{"count":2,"indices":{"bufferView":1,"componentType":5121},"values":{"bufferView":1,"byteOffset":4}}"#
        } else {
            ""
        };
        let fuzzed = b.accessor(format!(
            r#"{{"bufferView":1{offset},"componentType":{component},"normalized":{normalized},"count":{count},"type":"{ty}","min":[0,0,0],"max":[1,1,1]{sparse}}}"#
        ));
        let primitive = match SEMANTICS[semantic] {
            "POSITION" => format!(r#"{{"attributes":{{"POSITION":{fuzzed}}},"mode":{mode}}}"#),
            "indices" => format!(r#"{{"attributes":{{"POSITION":{position}}},"indices":{fuzzed},"mode":{mode}}}"#),
            other => format!(r#"{{"attributes":{{"POSITION":{position},"{other}":{fuzzed}}},"mode":{mode}}}"#),
        };
        let mut json = b.json(&primitive);
        if let Some(length) = declared_length {
            json = json.replacen(
                &format!(r#""byteLength": {}"#, b.bin.len()),
                &format!(r#""byteLength": {length}"#),
                1,
            );
        }
        check_outcome(gltf_loader::load_slice(json.as_bytes(), None, Path::new("fuzz.gltf")))?;
        let glb = b.glb(&primitive);
        check_outcome(gltf_loader::load_slice(&glb, None, Path::new("fuzz.glb")))?;
    }

    /// A valid GLB with arbitrary bytes overwritten.
    #[test]
    fn corrupted_glb_never_panics(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let (mut b, position) = triangle_builder();
        let normal = b.vec3(&[[0.0, 0.0, 1.0]; 3]);
        let indices = b.indices(&[0, 1, 2, 2, 1, 0]);
        let mut glb = b.glb(&format!(
            r#"{{"attributes":{{"POSITION":{position},"NORMAL":{normal}}},"indices":{indices}}}"#
        ));
        prop_assert!(gltf_loader::load_slice(&glb, None, Path::new("ok.glb")).is_ok());
        for (at, byte) in edits {
            let at = at.index(glb.len());
            glb[at] = byte;
        }
        if truncate {
            glb.truncate(cut.index(glb.len()));
        }
        check_outcome(gltf_loader::load_slice(&glb, None, Path::new("corrupt.glb")))?;
    }

    /// OBJ text built from arbitrary statements.
    #[test]
    fn fuzzed_obj_never_panics(
        lines in prop::collection::vec(
            prop_oneof![
                (-3.0f32..3.0, -3.0f32..3.0, -3.0f32..3.0).prop_map(|(x, y, z)| format!("v {x} {y} {z}")),
                (0.0f32..1.0, 0.0f32..1.0).prop_map(|(u, v)| format!("vt {u} {v}")),
                Just("vn 0 0 1".to_string()),
                prop::collection::vec((-6i64..8, prop::option::of(-6i64..8), prop::option::of(-6i64..8)), 1..6)
                    .prop_map(|corners| {
                        let corners: Vec<String> = corners
                            .into_iter()
                            .map(|(v, t, n)| match (t, n) {
                                (None, None) => v.to_string(),
                                (t, n) => format!(
                                    "{v}/{}/{}",
                                    t.map_or(String::new(), |t| t.to_string()),
                                    n.map_or(String::new(), |n| n.to_string())
                                ),
                            })
                            .collect();
                        format!("f {}", corners.join(" "))
                    }),
                Just("o next".to_string()),
                Just("usemtl m".to_string()),
                Just("l 1 2".to_string()),
                Just("v nan 0 0".to_string()),
            ],
            0..24,
        ),
        mtl in prop::sample::select(vec!["", "newmtl m\nKd 1 1 1\n", "newmtl m\nKd 1\n", "newmtl m\nmap_Bump -bm\n", "newmtl m\nnorm -bm 2 n.png\n"]),
    ) {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let case = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = scratch(&format!("fuzz_obj_{case}"));
        write(&dir, "m.mtl", mtl);
        let path = write(&dir, "f.obj", format!("mtllib m.mtl\n{}\n", lines.join("\n")));
        check_outcome(loaders::load(&path))?;
        let _ = fs::remove_dir_all(&dir);
    }
}
