//! `tbn fix` end to end: safe writes (never over the input or an existing file unless
//! asked, nothing at all for bad input), OBJ to GLB, folders, and `tbn check DIR`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tbn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tbn"))
        .args(args)
        .output()
        .expect("tbn runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn scratch(name: &str) -> tbn_test_assets::Scratch {
    tbn_test_assets::Scratch::new(&format!("fix-cli-{name}"))
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// No temporary file of an interrupted or refused write is left in `dir`.
fn no_temporaries(dir: &Path) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "{name} left in {}", dir.display());
    }
}

/// A copy of the shared NormalTangentTest (a normal map, no stored tangents) as a .gltf
/// with its .bin and images, in `dir`.
fn normal_tangent_test(dir: &Path) -> Option<PathBuf> {
    let src = tbn_test_assets::dir_or_skip()?.join("NormalTangentTest/glTF");
    for e in std::fs::read_dir(&src).expect("asset folder").flatten() {
        std::fs::copy(e.path(), dir.join(e.file_name())).expect("copies");
    }
    Some(dir.join("NormalTangentTest.gltf"))
}

#[test]
fn it_never_writes_over_the_input_or_an_existing_file_unless_asked() {
    let dir = scratch("safe");
    let Some(input) = normal_tangent_test(&dir) else {
        return;
    };
    let original = std::fs::read(&input).expect("reads");
    // Over the input: refused without --in-place.
    let o = tbn(&["fix", s(&input), "--out", s(&input)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--in-place"), "{}", text(&o));
    assert_eq!(std::fs::read(&input).expect("reads"), original);
    // A new output is written; again without --force it is refused and kept.
    let out = dir.join("out/fixed.glb");
    let o = tbn(&["fix", s(&input), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("fixed"), "{}", text(&o));
    let written = std::fs::read(&out).expect("written");
    std::fs::write(&out, b"not a glb").expect("writes");
    let o = tbn(&["fix", s(&input), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--force"), "{}", text(&o));
    assert_eq!(std::fs::read(&out).expect("reads"), b"not a glb");
    let o = tbn(&["fix", s(&input), "--out", s(&out), "--force"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(std::fs::read(&out).expect("reads"), written);
    // Fixing the fixed file writes an identical copy and says it was unchanged.
    let again = dir.join("out/again.glb");
    let o = tbn(&["fix", s(&out), "--out", s(&again)]);
    assert!(text(&o).contains("unchanged"), "{}", text(&o));
    assert_eq!(std::fs::read(&again).expect("written"), written);
    // In place: the .gltf and its own .bin are rewritten, and a second run writes nothing.
    let o = tbn(&["fix", s(&input), "--in-place"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let fixed = std::fs::read(&input).expect("reads");
    assert_ne!(fixed, original);
    let o = tbn(&["fix", s(&input), "--in-place"]);
    assert!(
        text(&o).contains("unchanged (nothing to write)"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(&input).expect("reads"), fixed);
    no_temporaries(&dir);
    no_temporaries(&dir.join("out"));
}

#[test]
fn bad_input_is_named_and_nothing_is_written() {
    let dir = scratch("bad");
    let Some(input) = normal_tangent_test(&dir) else {
        return;
    };
    let glb_src = tbn_test_assets::dir_or_skip()
        .expect("checked")
        .join("NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    let glb = std::fs::read(glb_src).expect("reads");
    let truncated = dir.join("truncated.glb");
    std::fs::write(&truncated, &glb[..glb.len() / 2]).expect("writes");
    // A .gltf whose .bin is missing.
    let lonely = dir.join("lonely/NormalTangentTest.gltf");
    std::fs::create_dir_all(lonely.parent().expect("parent")).expect("dir");
    std::fs::copy(&input, &lonely).expect("copies");
    // Accessors out of range: the position accessor claims more elements than its view.
    let json = std::fs::read_to_string(&input).expect("reads");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let position = v["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .expect("index");
    let mut v2 = v.clone();
    v2["accessors"][position as usize]["count"] = 100_000_000u64.into();
    let out_of_range = dir.join("range.gltf");
    std::fs::write(&out_of_range, serde_json::to_vec(&v2).expect("json")).expect("writes");
    let not_a_folder = dir.join("plain-file");
    std::fs::write(&not_a_folder, b"x").expect("writes");
    let cases: [(&Path, PathBuf, &[&str]); 4] = [
        (&truncated, dir.join("o1.glb"), &["truncated.glb", "GLB"]),
        (
            &lonely,
            dir.join("o2.glb"),
            &["NormalTangentTest0.bin", "cannot read"],
        ),
        (
            &out_of_range,
            dir.join("o3.glb"),
            &["range.gltf", "accessor"],
        ),
        (&input, not_a_folder.join("o4.glb"), &["plain-file"]),
    ];
    for (input, out, names) in cases {
        let before = std::fs::read(input).expect("reads");
        let o = tbn(&["fix", s(input), "--out", s(&out)]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        for n in names {
            assert!(
                text(&o).contains(n),
                "{} should name {n}: {}",
                input.display(),
                text(&o)
            );
        }
        assert!(!out.exists(), "{} written", out.display());
        assert_eq!(
            std::fs::read(input).expect("reads"),
            before,
            "input changed"
        );
    }
    no_temporaries(&dir);
}

#[test]
fn an_obj_becomes_a_glb_that_checks_and_renders_like_it() {
    let Some(assets) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let dir = scratch("obj");
    let obj = assets.join("AvocadoOBJ/avocado.obj");
    let glb = dir.join("avocado.glb");
    let o = tbn(&["fix", s(&obj), "--out", s(&glb)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    // The stored tangents are MikkTSpace's on every corner.
    let o = tbn(&["check", s(&glb), "--json"]);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let p = &report["files"][0]["primitives"][0];
    assert_eq!(p["decision"]["action"], "keep-stored", "{p}");
    assert_eq!(p["stored_tangents"]["vs_mikktspace"]["w_mismatches"], 0);
    assert_eq!(
        p["stored_tangents"]["vs_mikktspace"]["within_0_01_deg"],
        1.0
    );
    // The images are inside; the UVs were flipped to glTF's origin: it renders like the OBJ.
    let render = |file: &Path, png: &Path| {
        let o = tbn(&[
            "render",
            s(file),
            "--out",
            s(png),
            "--size",
            "256x256",
            "--view",
            "lit",
            "--both-sides",
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        image::open(png).expect("png").to_rgb8()
    };
    let (a, b) = (
        render(&obj, &dir.join("obj.png")),
        render(&glb, &dir.join("glb.png")),
    );
    let diff: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| u64::from(x.abs_diff(*y)))
        .sum();
    let mean = diff as f64 / a.as_raw().len() as f64;
    eprintln!("avocado.obj vs its GLB, lit 256x256: mean difference {mean:.3}/255");
    assert!(mean < 0.5, "mean difference {mean}");
    if let Some(reports) = tbn_test_assets::node::validate(&[&glb]) {
        assert_eq!(reports[0].errors, 0, "{:?}", reports[0].codes);
    }
}

#[test]
fn a_folder_is_fixed_file_by_file_and_one_bad_file_stops_nothing() {
    let Some(assets) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let dir = scratch("folder");
    let input = dir.join("in");
    std::fs::create_dir_all(input.join("sub")).expect("dirs");
    std::fs::copy(
        assets.join("NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb"),
        input.join("mirror.glb"),
    )
    .expect("copies");
    let sub = normal_tangent_test(&input.join("sub")).expect("copied");
    // A twin referring to the same .bin and images: fixed in parallel, both copy them.
    std::fs::copy(&sub, input.join("sub/twin.gltf")).expect("copies");
    std::fs::write(input.join("broken.gltf"), b"{ not json").expect("writes");
    let out = dir.join("out");
    let o = tbn(&["fix", s(&input), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let t = text(&o);
    assert!(
        t.contains("fixed") && t.contains("unchanged") && t.contains("failed"),
        "{t}"
    );
    assert!(t.contains("failed: ") && t.contains("broken.gltf"), "{t}");
    assert!(out.join("mirror.glb").exists() && out.join("sub/NormalTangentTest.gltf").exists());
    assert!(out.join("sub/NormalTangentTest.bin").exists() && !out.join("broken.gltf").exists());
    assert!(out.join("sub/twin.gltf").exists() && out.join("sub/twin.bin").exists());
    no_temporaries(&out.join("sub"));
    // JSON Lines: one object per file.
    let o = tbn(&["fix", s(&input), "--out", s(&dir.join("out2")), "--json"]);
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    let mut statuses: Vec<&str> = lines
        .iter()
        .map(|l| l["status"].as_str().expect("status"))
        .collect();
    statuses.sort_unstable();
    assert_eq!(statuses, ["failed", "fixed", "fixed", "unchanged"]);
    // `tbn check` takes the folder too.
    let o = tbn(&["check", s(&input)]);
    let t = text(&o);
    assert!(
        t.contains("mirror.glb")
            && t.contains("NormalTangentTest.gltf")
            && t.contains("broken.gltf"),
        "{t}"
    );
}
