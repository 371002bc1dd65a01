//! `tbn fix` checked from outside: the Khronos glTF validator on its output for every
//! shared asset, and glTF Transform's MikkTSpace tangents against ours, corner by corner.
//! Need the shared assets and the node tools (`cargo xtask test` installs them); skipped
//! with a notice without.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec4;
use tbn_core::Scene;

fn scratch(name: &str) -> tbn_test_assets::Scratch {
    tbn_test_assets::Scratch::new(&format!("fix-peers-{name}"))
}

/// `tbn fix INPUT --out OUTPUT [extra]`, which must succeed.
fn fix(input: &Path, output: &Path, extra: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_tbn"))
        .arg("fix")
        .arg(input)
        .arg("--out")
        .arg(output)
        .args(extra)
        .output()
        .expect("tbn runs");
    assert!(
        o.status.success(),
        "tbn fix {}: {}{}",
        input.display(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The glTF and GLB files of the shared assets.
fn gltf_assets(dir: &Path) -> Vec<PathBuf> {
    tbn_test_assets::FILES
        .iter()
        .filter(|f| !f.ends_with(".obj"))
        .map(|f| dir.join(f))
        .collect()
}

#[test]
fn every_fixed_asset_passes_the_validator_with_no_issue_its_input_lacked() {
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    if tbn_test_assets::node_modules_or_skip().is_none() {
        return;
    }
    let out = scratch("validator");
    for (k, input) in gltf_assets(&dir).iter().enumerate() {
        let outputs = [
            out.join(format!("{k}.glb")),
            out.join(format!("{k}/fixed.gltf")),
        ];
        for o in &outputs {
            fix(input, o, &[]);
        }
        let reports = tbn_test_assets::node::validate(&[input, &outputs[0], &outputs[1]])
            .expect("checked above");
        let before = &reports[0];
        for after in &reports[1..] {
            eprintln!(
                "{}: {:?} -> {:?}",
                input.display(),
                before.codes,
                after.codes
            );
            assert_eq!(
                after.errors,
                0,
                "{}: {:?}",
                after.file.display(),
                after.codes
            );
            for (code, &n) in &after.codes {
                let had = before.codes.get(code).copied().unwrap_or(0);
                assert!(
                    n <= had,
                    "{} has {n} × {code}, its input {} {had}",
                    after.file.display(),
                    input.display()
                );
            }
        }
    }
}

/// A vertex as its position, normal and UV bits, to match corners between two files.
type Key = [u32; 8];

fn key(p: &tbn_core::Primitive, uv_set: usize, v: usize) -> Key {
    let (pos, n, uv) = (p.positions[v], p.normals[v], p.uv_sets[uv_set][v]);
    [pos.x, pos.y, pos.z, n.x, n.y, n.z, uv.x, uv.y].map(f32::to_bits)
}

/// Triangle `tri` of `p` as its corners' keys in a canonical rotation (smallest key first,
/// winding kept), with the corner positions in that order.
fn canonical(p: &tbn_core::Primitive, uv_set: usize, tri: usize) -> ([Key; 3], [usize; 3]) {
    let corners = [0, 1, 2].map(|c| 3 * tri + c);
    let keys = corners.map(|c| key(p, uv_set, p.indices[c] as usize));
    let first = (0..3).min_by_key(|&c| keys[c]).unwrap_or(0);
    let order = [0, 1, 2].map(|c| (first + c) % 3);
    (order.map(|c| keys[c]), order.map(|c| corners[c]))
}

/// Each triangle of `p` by [`canonical`] key, with its corners' stored tangents.
fn triangles(p: &tbn_core::Primitive, uv_set: usize) -> HashMap<[Key; 3], [Vec4; 3]> {
    let t = p.tangents.as_ref().expect("tangents");
    let mut out = HashMap::new();
    for tri in 0..p.indices.len() / 3 {
        let (keys, corners) = canonical(p, uv_set, tri);
        out.entry(keys)
            .or_insert(corners.map(|c| t[p.indices[c] as usize]));
    }
    out
}

/// Whether triangle `tri` of `p` has zero area in UV set `uv_set`.
fn zero_uv_area(p: &tbn_core::Primitive, uv_set: usize, tri: usize) -> bool {
    let uv = |c: usize| p.uv_sets[uv_set][p.indices[3 * tri + c] as usize];
    (uv(1) - uv(0)).perp_dot(uv(2) - uv(0)) == 0.0
}

fn angle_deg(a: Vec4, b: Vec4) -> f64 {
    let (a, b) = (a.truncate().as_dvec3(), b.truncate().as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

fn load(path: &Path) -> Scene {
    tbn_core::loaders::load(path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn our_tangents_equal_gltf_transforms_corner_by_corner() {
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    if tbn_test_assets::node_tool_or_skip("gltf-transform").is_none() {
        return;
    }
    let out = scratch("gltf-transform");
    let mut compared = 0usize;
    for (k, input) in gltf_assets(&dir).iter().enumerate() {
        let scene = load(input);
        let mapped = scene.primitives().any(|(_, p)| {
            scene
                .material_of(&p.primitive)
                .is_some_and(|m| m.normal_texture.is_some())
        });
        if !mapped {
            continue;
        }
        let (ours, theirs) = (
            out.join(format!("{k}-tbn.glb")),
            out.join(format!("{k}-gt.glb")),
        );
        fix(input, &ours, &["--regenerate"]);
        tbn_test_assets::node::gltf_transform_tangents(input, &theirs, true)
            .expect("checked above");
        let (a, b) = (load(&ours), load(&theirs));
        for ((m, pa), (_, pb)) in a.primitives().zip(b.primitives()) {
            let Some(material) = a.material_of(&pa.primitive) else {
                continue;
            };
            let Some(normal) = material.normal_texture else {
                continue;
            };
            let set = normal.texture.uv_set() as usize;
            let theirs = triangles(&pb.primitive, set);
            let ours = pa.primitive.tangents.as_ref().expect("written");
            // The C MikkTSpace (bevy_mikktspace is byte-exact with it) on our output.
            let reference = tbn_core::generate(
                &pa.primitive,
                &tbn_core::TangentOptions {
                    uv_set: set,
                    ..tbn_core::TangentOptions::new(tbn_core::TangentMethod::MikkTSpaceReference)
                },
            )
            .expect("reference");
            let (mut matched, mut worst, mut w_differ) = (0usize, 0f64, 0usize);
            let (mut zero_area, mut worst_vs_reference) = (0usize, 0f64);
            for tri in 0..pa.primitive.indices.len() / 3 {
                let (keys, corners) = canonical(&pa.primitive, set, tri);
                let Some(u) = theirs.get(&keys) else { continue };
                for (k, &c) in corners.iter().enumerate() {
                    let t = ours[pa.primitive.indices[c] as usize];
                    if zero_uv_area(&pa.primitive, set, tri) {
                        // glTF Transform's MikkTSpace treats these triangles otherwise than
                        // the C reference does: compare them with the reference instead.
                        zero_area += 1;
                        let r = reference.corner(&pa.primitive.indices, c);
                        assert_eq!(t.w, r.w, "{} mesh {m} corner {c}", input.display());
                        worst_vs_reference = worst_vs_reference.max(angle_deg(t, r));
                        continue;
                    }
                    matched += 1;
                    w_differ += usize::from(t.w != u[k].w);
                    worst = worst.max(angle_deg(t, u[k]));
                }
            }
            let total = pa.primitive.indices.len();
            eprintln!(
                "{} mesh {m}: {matched} of {total} corners matched with glTF Transform, w differs on \
                 {w_differ}, max {worst:.5}°; {zero_area} corners of zero-UV-area triangles against \
                 the C reference: max {worst_vs_reference:.5}°",
                input.display()
            );
            assert_eq!(w_differ, 0, "{} mesh {m}", input.display());
            assert!(worst <= 0.01, "{} mesh {m}: {worst}°", input.display());
            assert!(
                worst_vs_reference <= 0.01,
                "{} mesh {m}: {worst_vs_reference}°",
                input.display()
            );
            // Triangles repeated with the same corners are matched once.
            assert!(
                (matched + zero_area) as f64 >= 0.99 * total as f64,
                "{} mesh {m}: {matched} + {zero_area} of {total}",
                input.display()
            );
            compared += matched;
        }
    }
    assert!(compared > 0);
}
