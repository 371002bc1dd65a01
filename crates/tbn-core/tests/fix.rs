//! `tbn_core::fix`: the tangents a scene needs written into the file itself, and nothing
//! else changed. Round trips on every shared asset (stored tangents then agree with
//! MikkTSpace on every corner, and a second fix is a no-op byte for byte), and a
//! hand-written fixture with everything glTF can hold besides (animations, skins, morph
//! targets, two UV sets, colours, joints and weights, a custom attribute, `extras`, an
//! unknown extension) compared field by field and value by value.
#![allow(clippy::unwrap_used)] // a failure is the test failing

mod common;

use common::assets;
use serde_json::{Value, json};
use tbn_core::diagnostics::examine_scene;
use tbn_core::fix::{Action, Container, FixOptions, fix_gltf, obj_to_gltf};
use tbn_test_assets::gltf::base64;

/// Fixes a shared asset (by its path under the assets folder) into `container`.
fn fix_asset(file: &str, container: Container) -> (tbn_core::fix::Fixed, std::path::PathBuf) {
    let dir = assets().unwrap();
    let path = dir.join(file);
    // Every tangent written by tbn, so every one can be compared with MikkTSpace.
    let options = FixOptions {
        regenerate: true,
        ..FixOptions::default()
    };
    let fixed = if file.ends_with(".obj") {
        let scene = tbn_core::loaders::obj::load(&path).unwrap();
        obj_to_gltf(&scene, &path, &options, container, "out.bin").unwrap()
    } else {
        let bytes = std::fs::read(&path).unwrap();
        fix_gltf(
            &bytes,
            path.parent(),
            &path,
            &options,
            container,
            Some("out.bin"),
        )
        .unwrap()
    };
    (fixed, path)
}

#[test]
fn regenerated_assets_store_mikktspace_on_every_corner_and_fixing_again_changes_nothing() {
    if assets().is_none() {
        return;
    }
    for file in tbn_test_assets::FILES {
        let (fixed, path) = fix_asset(file, Container::Glb);
        let dir = path.parent().unwrap();
        // The GLB refers to no file of its own but what it did not embed.
        let scene = tbn_core::loaders::gltf::load_slice(&fixed.document, Some(dir), &path)
            .unwrap_or_else(|e| panic!("{file}: the output does not load: {e}"));
        for d in examine_scene(&scene) {
            let needs = scene.meshes[d.mesh]
                .primitives
                .iter()
                .find(|p| p.index == d.primitive)
                .and_then(|p| scene.material_of(&p.primitive))
                .is_some_and(|m| m.needs_tangents());
            if !needs {
                continue;
            }
            let lint = d.stored_tangents.as_ref().expect("tangents stored");
            let agreement = lint.vs_mikktspace.expect("compared");
            assert_eq!(
                agreement.w_mismatches, 0,
                "{file} mesh {}: {agreement:?}",
                d.mesh
            );
            assert_eq!(
                agreement.within_0_01_deg, 1.0,
                "{file} mesh {}: {agreement:?}",
                d.mesh
            );
        }
        let again = fix_gltf(
            &fixed.document,
            Some(dir),
            &path,
            &FixOptions::default(),
            Container::Glb,
            Some("out.bin"),
        )
        .unwrap();
        assert!(!again.changed, "{file}: {:?}", again.changes);
        assert_eq!(again.document, fixed.document, "{file}: not byte for byte");
        assert!(
            again
                .changes
                .iter()
                .all(|c| matches!(c.action, Action::KeptStored | Action::NotNeeded))
        );
    }
}

#[test]
fn an_asset_that_needs_nothing_comes_back_as_its_own_bytes() {
    if assets().is_none() {
        return;
    }
    // NormalTangentMirrorTest stores valid MikkTSpace tangents.
    let path = assets()
        .unwrap()
        .join("NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    let bytes = std::fs::read(&path).unwrap();
    let fixed = fix_gltf(
        &bytes,
        path.parent(),
        &path,
        &FixOptions::default(),
        Container::Glb,
        None,
    )
    .unwrap();
    assert!(!fixed.changed);
    assert_eq!(fixed.document, bytes);
}

/// A hand-written file with everything a fix must keep: the mirrored quad pair (whose
/// seam vertices MikkTSpace splits) with two UV sets, colours, joints, weights, a custom
/// attribute of 2-byte elements, a morph target; a skin, an animation, a camera, `extras`
/// and an unknown extension.
fn rich_fixture() -> (String, Vec<u8>) {
    let positions: [[f32; 3]; 6] = [
        [0., 0., 0.],
        [1., 0., 0.],
        [1., 1., 0.],
        [0., 1., 0.],
        [2., 0., 0.],
        [2., 1., 0.],
    ];
    let uv0: [[f32; 2]; 6] = [[0., 1.], [1., 1.], [1., 0.], [0., 0.], [0., 1.], [0., 0.]];
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut push = |bytes: Vec<u8>, stride: Option<usize>| {
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let mut v = json!({ "buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len() });
        if let Some(s) = stride {
            v["byteStride"] = s.into();
        }
        bin.extend(bytes);
        views.push(v);
        views.len() - 1
    };
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let pos = push(f32s(&positions.concat()), None);
    let nrm = push(f32s(&[[0f32, 0., 1.]; 6].concat()), None);
    let t0 = push(f32s(&uv0.concat()), None);
    let t1 = push(
        f32s(&(0..12).map(|i| i as f32 * 0.1).collect::<Vec<_>>()),
        None,
    );
    let col = push((0..24).map(|i| (i * 10) as u8).collect(), None);
    let joints = push((0..24).map(|i| (i % 3) as u8).collect(), None);
    let weights = push(f32s(&[[0.5f32, 0.25, 0.25, 0.]; 6].concat()), None);
    // 2-byte elements, padded to a stride of 4 as vertex attributes must be.
    let custom = push(
        (0..6u16)
            .flat_map(|i| [(i * 7).to_le_bytes(), [0, 0]].concat())
            .collect(),
        Some(4),
    );
    let dpos = push(
        f32s(&(0..18).map(|i| i as f32 * 0.01).collect::<Vec<_>>()),
        None,
    );
    let idx = push(
        [0u16, 1, 2, 0, 2, 3, 1, 4, 5, 1, 5, 2]
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect(),
        None,
    );
    let ibm = push(
        f32s(&[
            1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.,
        ]),
        None,
    );
    let times = push(f32s(&[0.0, 1.0]), None);
    let moves = push(f32s(&[0., 0., 0., 0., 1., 0.]), None);
    let acc = |view: usize, ct: u32, ty: &str, count: usize| json!({ "bufferView": view, "componentType": ct, "count": count, "type": ty });
    let mut accessors = vec![
        acc(pos, 5126, "VEC3", 6),
        acc(nrm, 5126, "VEC3", 6),
        acc(t0, 5126, "VEC2", 6),
        acc(t1, 5126, "VEC2", 6),
        acc(col, 5121, "VEC4", 6),
        acc(joints, 5121, "VEC4", 6),
        acc(weights, 5126, "VEC4", 6),
        acc(custom, 5123, "SCALAR", 6),
        acc(dpos, 5126, "VEC3", 6),
        acc(idx, 5123, "SCALAR", 12),
        acc(ibm, 5126, "MAT4", 1),
        acc(times, 5126, "SCALAR", 2),
        acc(moves, 5126, "VEC3", 2),
    ];
    accessors[0]["min"] = json!([0, 0, 0]);
    accessors[0]["max"] = json!([2, 1, 0]);
    accessors[4]["normalized"] = true.into();
    accessors[8]["min"] = json!([0, 0.01, 0.02]);
    accessors[8]["max"] = json!([0.15, 0.16, 0.17]);
    accessors[11]["min"] = json!([0.0]);
    accessors[11]["max"] = json!([1.0]);
    let doc = json!({
        "asset": { "version": "2.0", "generator": "hand-written", "copyright": "CC0 tbn tests" },
        "extensionsUsed": ["VENDOR_thing"],
        "extensions": { "VENDOR_thing": { "kept": [1, 2, 3] } },
        "extras": { "note": "top-level extras" },
        "scene": 0,
        "scenes": [{ "nodes": [0, 1], "extras": { "s": 1 } }],
        "nodes": [
            { "mesh": 0, "skin": 0, "extras": { "n": true } },
            { "name": "joint", "translation": [0, 0, 0], "camera": 0 }
        ],
        "cameras": [{ "type": "perspective", "perspective": { "yfov": 0.8, "znear": 0.1 } }],
        "skins": [{ "joints": [1], "inverseBindMatrices": 10 }],
        "animations": [{ "channels": [{ "sampler": 0, "target": { "node": 1, "path": "translation" } }],
                         "samplers": [{ "input": 11, "output": 12 }] }],
        "meshes": [{ "name": "pair", "extras": { "m": "x" }, "weights": [0.5],
            "primitives": [{
                "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TEXCOORD_1": 3,
                                "COLOR_0": 4, "JOINTS_0": 5, "WEIGHTS_0": 6, "_CUSTOM": 7 },
                "targets": [{ "POSITION": 8 }],
                "indices": 9, "material": 0, "extras": { "p": 2 },
                "extensions": { "VENDOR_thing": { "also": "kept" } }
            }]
        }],
        "materials": [{ "name": "m", "normalTexture": { "index": 0, "scale": 0.8 }, "extras": { "x": 1 } }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": "normal.png" }],
        "buffers": [{ "byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin)) }],
        "bufferViews": views,
        "accessors": accessors,
    });
    (serde_json::to_string_pretty(&doc).unwrap(), bin)
}

/// Element `k` of accessor `a` as bytes (packed), read through its view from `buffers`.
fn element(doc: &Value, buffers: &[Vec<u8>], a: usize, k: usize) -> Vec<u8> {
    let acc = &doc["accessors"][a];
    let size = match acc["componentType"].as_u64().unwrap() {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    } * match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT4" => 16,
        other => panic!("{other}"),
    };
    let view = &doc["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let stride = view["byteStride"].as_u64().map_or(size, |s| s as usize);
    let at = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize
        + k * stride;
    buffers[view["buffer"].as_u64().unwrap() as usize][at..at + size].to_vec()
}

/// Every element of accessor `a`.
fn all(doc: &Value, buffers: &[Vec<u8>], a: usize) -> Vec<Vec<u8>> {
    let n = doc["accessors"][a]["count"].as_u64().unwrap() as usize;
    (0..n).map(|k| element(doc, buffers, a, k)).collect()
}

fn index_list(doc: &Value, buffers: &[Vec<u8>], a: usize) -> Vec<usize> {
    all(doc, buffers, a)
        .iter()
        .map(|b| match b.len() {
            2 => u16::from_le_bytes([b[0], b[1]]) as usize,
            _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
        })
        .collect()
}

#[test]
fn a_fix_keeps_everything_it_does_not_mean_to_change() {
    let (json, bin) = rich_fixture();
    let dir = tbn_test_assets::Scratch::new("fix-rich");
    let path = dir.join("rich.gltf");
    let fixed = fix_gltf(
        json.as_bytes(),
        Some(&dir),
        &path,
        &FixOptions::default(),
        Container::Gltf,
        Some("rich.bin"),
    )
    .unwrap();
    assert!(fixed.changed);
    let Action::WroteTangents {
        split_vertices,
        added_vertices,
        ..
    } = fixed.changes[0].action
    else {
        panic!("{:?}", fixed.changes);
    };
    // The seam vertices 1 and 2 are shared by a mirrored and an unmirrored quad.
    assert_eq!((split_vertices, added_vertices), (2, 2));
    let before: Value = serde_json::from_str(&json).unwrap();
    let after: Value = serde_json::from_slice(&fixed.document).unwrap();
    // Untouched parts, as they were.
    for key in [
        "extensionsUsed",
        "extensions",
        "extras",
        "scene",
        "scenes",
        "nodes",
        "cameras",
        "materials",
        "textures",
        "images",
    ] {
        assert_eq!(after[key], before[key], "{key}");
    }
    assert_eq!(after["asset"]["copyright"], before["asset"]["copyright"]);
    assert_eq!(
        after["asset"]["generator"],
        format!("hand-written; tbn fix {}", env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(
        after["animations"][0]["channels"],
        before["animations"][0]["channels"]
    );
    assert_eq!(after["skins"][0]["joints"], before["skins"][0]["joints"]);
    let (mb, ma) = (&before["meshes"][0], &after["meshes"][0]);
    for key in ["name", "extras", "weights"] {
        assert_eq!(ma[key], mb[key], "mesh {key}");
    }
    let (pb, pa) = (&mb["primitives"][0], &ma["primitives"][0]);
    for key in ["material", "extras", "extensions"] {
        assert_eq!(pa[key], pb[key], "primitive {key}");
    }
    let mut names: Vec<&String> = pa["attributes"].as_object().unwrap().keys().collect();
    names.retain(|n| *n != "TANGENT");
    assert_eq!(
        names,
        pb["attributes"]
            .as_object()
            .unwrap()
            .keys()
            .collect::<Vec<_>>()
    );
    // Values: every corner's every attribute (and morph delta) is what it was.
    // The buffer was a data URI, and stays one.
    assert!(fixed.bin.is_none());
    let uri = after["buffers"][0]["uri"].as_str().unwrap();
    let data = base64::decode(uri.split_once("base64,").unwrap().1).unwrap();
    assert_eq!(after["buffers"][0]["byteLength"], data.len());
    assert_eq!(
        data[..bin.len()],
        bin[..],
        "the old bytes stay, new ones after them"
    );
    let (bufs_before, bufs_after) = (vec![bin], vec![data]);
    let ib = index_list(
        &before,
        &bufs_before,
        pb["indices"].as_u64().unwrap() as usize,
    );
    let ia = index_list(
        &after,
        &bufs_after,
        pa["indices"].as_u64().unwrap() as usize,
    );
    assert_eq!(ib.len(), ia.len());
    let pairs: Vec<(usize, usize)> = names
        .iter()
        .map(|n| {
            (
                pb["attributes"][*n].as_u64().unwrap() as usize,
                pa["attributes"][*n].as_u64().unwrap() as usize,
            )
        })
        .chain([(
            pb["targets"][0]["POSITION"].as_u64().unwrap() as usize,
            pa["targets"][0]["POSITION"].as_u64().unwrap() as usize,
        )])
        .collect();
    for (ab, aa) in pairs {
        let (vb, va) = (all(&before, &bufs_before, ab), all(&after, &bufs_after, aa));
        assert_eq!(va.len(), 8, "accessor {aa}: 6 vertices and 2 copies");
        for (c, (&x, &y)) in ib.iter().zip(&ia).enumerate() {
            assert_eq!(vb[x], va[y], "accessor {ab} → {aa}, corner {c}");
        }
        for key in ["componentType", "type", "normalized", "min", "max"] {
            assert_eq!(
                after["accessors"][aa][key], before["accessors"][ab][key],
                "accessor {aa} {key}"
            );
        }
    }
    // The skin's and the animation's accessors hold what they held.
    for (b, a) in [
        (
            &before["skins"][0]["inverseBindMatrices"],
            &after["skins"][0]["inverseBindMatrices"],
        ),
        (
            &before["animations"][0]["samplers"][0]["input"],
            &after["animations"][0]["samplers"][0]["input"],
        ),
        (
            &before["animations"][0]["samplers"][0]["output"],
            &after["animations"][0]["samplers"][0]["output"],
        ),
    ] {
        let (b, a) = (b.as_u64().unwrap() as usize, a.as_u64().unwrap() as usize);
        assert_eq!(all(&after, &bufs_after, a), all(&before, &bufs_before, b));
    }
    // The file uses an extension tbn does not know, which might refer to accessors where
    // tbn cannot see: the replaced ones stay (13 + 10 expanded copies + TANGENT).
    assert_eq!(after["accessors"].as_array().unwrap().len(), 24);
    // Without it they go: 13, less the 10 replaced (8 attributes, the morph target, the
    // indices), plus their 10 copies and TANGENT; the skin and the animation still find
    // their data.
    let mut plain: Value = serde_json::from_str(&json).unwrap();
    let root = plain.as_object_mut().unwrap();
    root.remove("extensionsUsed");
    root.remove("extensions");
    plain["meshes"][0]["primitives"][0]
        .as_object_mut()
        .unwrap()
        .remove("extensions");
    let fixed_plain = fix_gltf(
        &serde_json::to_vec(&plain).unwrap(),
        Some(&dir),
        &path,
        &FixOptions::default(),
        Container::Gltf,
        Some("rich.bin"),
    )
    .unwrap();
    let after_plain: Value = serde_json::from_slice(&fixed_plain.document).unwrap();
    assert_eq!(after_plain["accessors"].as_array().unwrap().len(), 14);
    let uri = after_plain["buffers"][0]["uri"].as_str().unwrap();
    let data_plain = vec![base64::decode(uri.split_once("base64,").unwrap().1).unwrap()];
    for (b, a) in [
        (
            &before["skins"][0]["inverseBindMatrices"],
            &after_plain["skins"][0]["inverseBindMatrices"],
        ),
        (
            &before["animations"][0]["samplers"][0]["output"],
            &after_plain["animations"][0]["samplers"][0]["output"],
        ),
    ] {
        let (b, a) = (b.as_u64().unwrap() as usize, a.as_u64().unwrap() as usize);
        assert_eq!(
            all(&after_plain, &data_plain, a),
            all(&before, &bufs_before, b)
        );
    }
    // Fixing the output again changes nothing.
    let again = fix_gltf(
        &fixed.document,
        None,
        &path,
        &FixOptions::default(),
        Container::Gltf,
        Some("rich.bin"),
    )
    .unwrap();
    assert!(!again.changed);
    assert_eq!(again.document, fixed.document);
}

#[test]
fn strip_unused_removes_tangents_nothing_reads_and_their_data() {
    // A triangle with TANGENT and no material: nothing reads it.
    let (mut b, position) = tbn_test_assets::lenient::triangle();
    let normal = b.vec3(&[[0.0, 0.0, 1.0]; 3]);
    let tangent = {
        let v = b.view(
            &tbn_test_assets::gltf::Builder::floats(&[
                1., 0., 0., 1., 1., 0., 0., 1., 1., 0., 0., 1.,
            ]),
            None,
        );
        b.accessor(format!(
            r#"{{"bufferView":{v},"componentType":5126,"count":3,"type":"VEC4"}}"#
        ))
    };
    let json = b.json(&format!(
        r#"{{"attributes":{{"POSITION":{position},"NORMAL":{normal},"TANGENT":{tangent}}}}}"#
    ));
    let path = std::path::Path::new("strip.gltf");
    let options = FixOptions {
        strip_unused: true,
        compact: true,
        ..FixOptions::default()
    };
    let fixed = fix_gltf(
        json.as_bytes(),
        None,
        path,
        &options,
        Container::Gltf,
        Some("strip.bin"),
    )
    .unwrap();
    assert_eq!(fixed.changes[0].action, Action::RemovedTangents);
    let after: Value = serde_json::from_slice(&fixed.document).unwrap();
    assert!(
        after["meshes"][0]["primitives"][0]["attributes"]
            .get("TANGENT")
            .is_none()
    );
    assert_eq!(
        after["accessors"].as_array().unwrap().len(),
        2,
        "its accessor went"
    );
    assert_eq!(
        after["bufferViews"].as_array().unwrap().len(),
        2,
        "and its view"
    );
    // --compact dropped the 48 bytes: 36 + 36 are left.
    assert_eq!(after["buffers"][0]["byteLength"], 72);
    // Without --strip-unused they stay.
    let kept = fix_gltf(
        json.as_bytes(),
        None,
        path,
        &FixOptions::default(),
        Container::Gltf,
        Some("strip.bin"),
    )
    .unwrap();
    assert!(!kept.changed);
}

#[test]
fn a_file_that_does_not_load_is_refused_and_nothing_is_made() {
    for case in tbn_test_assets::lenient::broken() {
        let path = std::path::PathBuf::from(format!("{}.gltf", case.name));
        let e = fix_gltf(
            case.json.as_bytes(),
            None,
            &path,
            &FixOptions::default(),
            Container::Glb,
            None,
        )
        .expect_err(case.name)
        .to_string();
        assert!(
            e.contains(case.names) && e.contains("nothing written"),
            "{}: {e}",
            case.name
        );
    }
}
