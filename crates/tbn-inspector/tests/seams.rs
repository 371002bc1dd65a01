//! `tbn seams` end to end: every shared asset, the ranking's order, the exit codes, and
//! the same model in two formats giving the same seams.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::tbn;

use serde_json::Value;

fn json(o: &Output) -> Value {
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {o:?}"))
}

fn assets() -> Option<PathBuf> {
    tbn_test_assets::dir_or_skip()
}

/// Every chain listed in a `tbn seams --json` output, as (p95, visible length · scale,
/// cause).
fn ranked(v: &Value) -> Vec<(f64, f64, Option<String>)> {
    v["ranking"]
        .as_array()
        .expect("ranking")
        .iter()
        .map(|r| {
            let c = &r["chain"];
            let scale = r["world_scale"].as_f64().expect("scale");
            (
                c["jump"]["p95_deg"].as_f64().expect("p95"),
                c["visible_length"].as_f64().expect("length") * scale,
                c["cause"].as_str().map(str::to_owned),
            )
        })
        .collect()
}

#[test]
fn every_shared_asset_is_measured_and_ranked() {
    let Some(dir) = assets() else { return };
    for file in tbn_test_assets::FILES {
        let o = tbn(&["seams", "--json", "--top", "1000", file], &dir);
        assert!(matches!(o.status.code(), Some(0 | 1)), "{file}: {o:?}");
        let v = json(&o);
        assert!(
            v["errors"].as_array().is_some_and(Vec::is_empty),
            "{file}: {v}"
        );
        let chains = ranked(&v);
        let visible_deg = v["visible_deg"].as_f64().expect("threshold");
        let visible = chains.iter().filter(|c| c.0 >= visible_deg).count();
        assert_eq!(v["visible"].as_u64(), Some(visible as u64), "{file}");
        assert_eq!(
            o.status.code(),
            Some(u8::from(visible > 0).into()),
            "{file}"
        );
        // Visible chains first, by visible world length; every visible one has a cause,
        // the others none.
        for pair in chains.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            let (va, vb) = (a.0 >= visible_deg, b.0 >= visible_deg);
            assert!(va >= vb, "{file}: {a:?} before {b:?}");
            if va && vb {
                assert!(a.1 >= b.1, "{file}: {a:?} before {b:?}");
            } else if !va && !vb {
                assert!(a.0 >= b.0, "{file}: {a:?} before {b:?}");
            }
        }
        for c in &chains {
            assert_eq!(c.2.is_some(), c.0 >= visible_deg, "{file}: {c:?}");
        }
    }
}

#[test]
fn toycar_ranks_its_chains_with_causes_in_text_and_json() {
    let Some(dir) = assets() else { return };
    let file = "ToyCar/glTF/ToyCar.gltf";
    let o = tbn(&["seams", "--json", "--top", "3", file], &dir);
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    let v = json(&o);
    assert!(v["chains"].as_u64().is_some_and(|n| n > 100), "{v}");
    let top = ranked(&v);
    assert_eq!(top.len(), 3);
    assert!(top.iter().all(|c| c.2.is_some()), "{top:?}");
    let text =
        String::from_utf8_lossy(&tbn(&["seams", "--top", "3", file], &dir).stdout).into_owned();
    assert!(
        text.contains("#1 mesh") && text.contains("#3 mesh"),
        "{text}"
    );
    assert!(text.contains("cause: "), "{text}");
    // The Fabric's visible mirror chain runs round the one triangle `tbn check` finds
    // flipped (11518): no change of tangents, green, V, normals or texels removes its
    // jump, and the flipped triangle is named.
    let all = json(&tbn(&["seams", "--json", "--top", "10000", file], &dir));
    let fabric: Vec<&Value> = all["ranking"]
        .as_array()
        .expect("ranking")
        .iter()
        .filter(|r| r["name"] == "Fabric" && r["chain"]["cause"].is_string())
        .collect();
    assert_eq!(fabric.len(), 1, "{fabric:?}");
    let chain = &fabric[0]["chain"];
    assert_eq!(chain["cause"], "flipped-uv-triangle");
    let triangles: Vec<u64> = chain["edges"]
        .as_array()
        .expect("edges")
        .iter()
        .flat_map(|e| e["triangles"].as_array().cloned().unwrap_or_default())
        .filter_map(|t| t.as_u64())
        .collect();
    assert!(triangles.contains(&11518), "{triangles:?}");
    // `tbn check` carries the finding on the primitives `tbn seams` finds visible.
    let check = json(&tbn(&["check", "--json", file], &dir));
    let findings = check["files"][0]["primitives"]
        .as_array()
        .expect("primitives")
        .iter()
        .flat_map(|p| p["findings"].as_array().cloned().unwrap_or_default())
        .filter(|f| f["code"] == "visible-seams")
        .count();
    assert!(findings >= 1, "{check}");
}

#[test]
fn fine_texture_detail_fades_on_coarser_mips_and_a_flipped_triangle_does_not() {
    // ToyCar's worst texture chains run through a 3–4-texel dot grain that does not line
    // up across its seams: loud on level 0, averaged out three levels up (8 texels to one),
    // as the GPU shows it from afar. The Fabric's flipped UV triangle stays.
    let Some(dir) = assets() else { return };
    let file = "ToyCar/glTF/ToyCar.gltf";
    let at = |mip: &str| {
        json(&tbn(
            &["seams", "--json", "--top", "10000", "--mip", mip, file],
            &dir,
        ))
    };
    let (near, far) = (at("0"), at("3"));
    let key = |r: &Value| {
        (
            r["mesh"].clone(),
            r["chain"]["edges"][0]["triangles"].clone(),
        )
    };
    let p95 = |r: &Value| r["chain"]["jump"]["p95_deg"].as_f64().expect("p95");
    let ranked = |v: &Value| v["ranking"].as_array().cloned().expect("ranking");
    let (near, far) = (ranked(&near), ranked(&far));
    let texture = near
        .iter()
        .find(|r| r["chain"]["cause"] == "texture")
        .expect("a texture chain");
    let same = far
        .iter()
        .find(|r| key(r) == key(texture))
        .expect("the same chain");
    assert!(
        p95(same) < p95(texture) / 3.0,
        "{} → {}",
        p95(texture),
        p95(same)
    );
    let flipped = |v: &[Value]| {
        v.iter()
            .find(|r| r["chain"]["cause"] == "flipped-uv-triangle")
            .map(p95)
    };
    assert!(
        flipped(&far).is_some_and(|j| j > 20.0),
        "{:?}",
        flipped(&far)
    );
}

#[test]
fn the_mirror_test_has_no_shared_edges_to_measure() {
    // NormalTangentMirrorTest's 50 tiles are separate patches (200 boundary edges, 0 seam
    // and 0 mirror edges): its mirrored tiles meet no other island, so there is no seam
    // to jump across, with the stored tangents or with seed's.
    let Some(dir) = assets() else { return };
    let file = "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf";
    let check = json(&tbn(&["check", "--json", file], &dir));
    let p = &check["files"][0]["primitives"][0];
    assert_eq!(
        (p["uv_seam_edges"].as_u64(), p["boundary_edges"].as_u64()),
        (Some(0), Some(200))
    );
    assert_eq!(p["islands"]["mirror_edges"].as_u64(), Some(0));
    for extra in [&[][..], &["--method", "seed"]] {
        let mut args = vec!["seams", "--json", file];
        args.extend_from_slice(extra);
        let o = tbn(&args, &dir);
        assert_eq!(o.status.code(), Some(0), "{extra:?}");
        assert_eq!(json(&o)["chains"].as_u64(), Some(0), "{extra:?}");
    }
}

#[test]
fn the_avocado_in_two_formats_has_the_same_seams() {
    // The OBJ is the glTF converted (v flipped, the same map): with the same tangent
    // method, the same chains must jump alike.
    let Some(dir) = assets() else { return };
    let gltf = json(&tbn(
        &[
            "seams",
            "--json",
            "--method",
            "mikktspace",
            "Avocado/glTF/Avocado.gltf",
        ],
        &dir,
    ));
    let obj = json(&tbn(&["seams", "--json", "AvocadoOBJ/avocado.obj"], &dir));
    let (a, b) = (ranked(&gltf), ranked(&obj));
    assert_eq!(a.len(), b.len());
    assert!(!a.is_empty());
    for (x, y) in a.iter().zip(&b) {
        assert!((x.0 - y.0).abs() < 0.5, "{x:?} {y:?}");
        assert_eq!(x.2, y.2);
    }
}

#[test]
fn a_missing_file_is_an_error() {
    let o = tbn(&["seams", "no-such-file.gltf"], Path::new("."));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-file.gltf"));
}
