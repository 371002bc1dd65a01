//! End-to-end tests of the `tbn` binary: help, exit codes, JSON shapes, and insta snapshots
//! of `tbn check --json` for every shared asset.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::tbn;

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn assets() -> Option<PathBuf> {
    tbn_test_assets::dir_or_skip()
}

/// A scratch folder for hand-made input files.
fn scratch(name: &str) -> tbn_test_assets::Scratch {
    tbn_test_assets::Scratch::new(&format!("cli-{name}"))
}

const QUAD_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
                        f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";

#[test]
fn help_on_every_subcommand() {
    let here = Path::new(".");
    for args in [
        &["--help"][..],
        &["check", "--help"],
        &["tangents", "--help"],
        &["seams", "--help"],
    ] {
        let o = tbn(args, here);
        assert!(o.status.success(), "{args:?}");
        assert!(stdout(&o).contains("Usage"), "{args:?}");
    }
    let o = tbn(&["tangents", "--help"], here);
    assert!(stdout(&o).contains("mikktspace-reference"));
}

#[test]
fn exit_codes() {
    let dir = scratch("exit");
    std::fs::write(dir.join("quad.obj"), QUAD_OBJ).unwrap();
    // A degenerate triangle (vertices 1, 1, 2) is a finding.
    std::fs::write(
        dir.join("degenerate.obj"),
        format!("{QUAD_OBJ}f 1/1/1 1/1/1 2/2/1\n"),
    )
    .unwrap();
    assert_eq!(tbn(&["check", "quad.obj"], &dir).status.code(), Some(0));
    let o = tbn(&["check", "degenerate.obj"], &dir);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o).contains("warning[degenerate-triangles]"),
        "{}",
        stdout(&o)
    );
    let o = tbn(&["check", "missing.gltf", "quad.obj"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stdout(&o).contains("missing.gltf: error"), "{}", stdout(&o));
    let o = tbn(&["tangents", "nope.obj"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.obj"));
    let o = tbn(&["check", "quad.txt"], &dir);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn tangents_json_shape() {
    let dir = scratch("json");
    std::fs::write(dir.join("quad.obj"), QUAD_OBJ).unwrap();
    for (method, w) in [
        ("mikktspace", 1.0),
        ("seed", -1.0),
        ("lengyel", 1.0),
        ("mikktspace-reference", 1.0),
    ] {
        let o = tbn(
            &["tangents", "quad.obj", "--method", method, "--json"],
            &dir,
        );
        assert_eq!(o.status.code(), Some(0), "{method}");
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
        let p = &v["primitives"][0];
        assert_eq!(p["mesh"], 0);
        assert_eq!(p["primitive"], 0);
        assert_eq!(p["vertex_count"], 4);
        assert_eq!(p["split_vertices"], 0);
        let t = p["tangents"].as_array().unwrap();
        assert_eq!(t.len(), 4);
        for t in t {
            assert_eq!(t, &serde_json::json!([1.0, 0.0, 0.0, w]), "{method}");
        }
    }
}

#[test]
fn check_json_snapshots_of_every_asset() {
    let Some(dir) = assets() else { return };
    for file in tbn_test_assets::FILES {
        let o = tbn(&["check", "--json", file], &dir);
        assert!(matches!(o.status.code(), Some(0 | 1)), "{file}: {o:?}");
        let name = file.rsplit('/').next().unwrap_or(file).replace(' ', "_");
        insta::assert_snapshot!(format!("check_{name}"), stdout(&o));
    }
}

#[test]
fn tangents_on_every_asset() {
    let Some(dir) = assets() else { return };
    let o = tbn(
        &[
            "tangents",
            "--json",
            "BoxWithSpaces/glTF/Box With Spaces.gltf",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    assert_eq!(v["primitives"][0]["vertex_count"], 24);
    assert_eq!(
        v["primitives"][0]["tangents"].as_array().map(Vec::len),
        Some(24)
    );
    for file in [
        "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
        "ToyCar/glTF/ToyCar.gltf",
        "AvocadoOBJ/avocado.obj",
        "LearnWgpuCube/cube.obj",
    ] {
        for method in [
            "seed",
            "lengyel",
            "mikktspace",
            "mikktspace-reference",
            "basis",
        ] {
            let o = tbn(&["tangents", "--json", "--method", method, file], &dir);
            assert!(matches!(o.status.code(), Some(0 | 1)), "{file} {method}");
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
            for p in v["primitives"].as_array().unwrap() {
                assert_eq!(
                    p["tangents"].as_array().map(Vec::len),
                    p["vertex_count"].as_u64().map(|n| n as usize)
                );
            }
        }
    }
}

#[test]
fn render_writes_png_and_never_overwrites() {
    let dir = scratch("render");
    let out = dir.join("fig2.png");
    let _ = std::fs::remove_file(&out);
    let o = tbn(
        &[
            "render", "--view", "compare", "--size", "96x48", "--out", "fig2.png",
        ],
        &dir,
    );
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let img = image_size(&out);
    assert_eq!(img, (96, 48));
    let before = std::fs::read(&out).unwrap();
    let o = tbn(
        &[
            "render", "--view", "lit", "--size", "32x32", "--out", "fig2.png",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(std::fs::read(&out).unwrap(), before);
    let o = tbn(&["render", "--view", "sideways", "--out", "x.png"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("method-diff"));
    let o = tbn(&["render", "--size", "0x5", "--out", "x.png"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let o = tbn(&["render", "--camera", "orbit:1,2", "--out", "x.png"], &dir);
    assert_eq!(o.status.code(), Some(2));
    for bad in ["NaN", "-1", "17"] {
        let arg = format!("--normal-scale={bad}");
        let o = tbn(&["render", &arg, "--out", "x.png"], &dir);
        assert_eq!(o.status.code(), Some(2), "--normal-scale {bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--normal-scale"));
    }
    assert!(!dir.join("x.png").exists());
    // Both options together render.
    let o = tbn(
        &[
            "render",
            "--both-sides",
            "--normal-scale",
            "0.5",
            "--size",
            "16x16",
            "--out",
            "both.png",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    assert_eq!(image_size(&dir.join("both.png")), (16, 16));
}

/// Width and height from a PNG's IHDR.
fn image_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).expect("png");
    assert_eq!(&b[1..4], b"PNG");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn render_every_view_of_a_shared_asset() {
    let Some(dir) = assets() else { return };
    let out = scratch("render-assets");
    for view in [
        "lit",
        "lit-flat",
        "compare",
        "tangent",
        "bitangent",
        "normal",
        "handedness",
        "uv",
        "texel-normal",
        "shading-normal",
        "method-diff",
    ] {
        let png = out.join(format!("{view}.png"));
        let o = tbn(
            &[
                "render",
                "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
                "--view",
                view,
                "--size",
                "64x64",
                "--camera",
                "front-ortho",
                "--force",
                "--out",
                png.to_str().unwrap(),
            ],
            &dir,
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{view}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(image_size(&png), (64, 64));
    }
}

/// `tbn --screenshot` under Xvfb: the window opens, renders the built-in scene and a
/// shared asset, and the saved PNG is not blank. Needs `xvfb-run` (`cargo xtask test`
/// installs it); skipped with a notice without it.
#[test]
fn screenshot_under_xvfb_is_not_blank() {
    if !Path::new("/usr/bin/xvfb-run").exists() {
        eprintln!("skipping: xvfb-run not found (apt-get install xvfb xauth)");
        return;
    }
    let dir = scratch("screenshot");
    let mut cases = vec![("builtin.png", None)];
    let asset = assets().map(|a| a.join("NormalTangentTest/glTF-Binary/NormalTangentTest.glb"));
    if let Some(a) = &asset {
        cases.push(("asset.png", Some(a.clone())));
    }
    for (name, file) in cases {
        let out = dir.join(name);
        let _ = std::fs::remove_file(&out);
        let mut cmd = Command::new("xvfb-run");
        cmd.args(["-a", "-s", "-screen 0 1024x768x24"])
            .arg(env!("CARGO_BIN_EXE_tbn"))
            .args(["--size", "640x400", "--screenshot"])
            .arg(&out)
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("WAYLAND_SOCKET");
        if let Some(f) = &file {
            cmd.arg(f);
        }
        let o = cmd.output().expect("xvfb-run runs");
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let img = image::open(&out).expect("a PNG").to_rgba8();
        assert!(
            img.width() >= 600 && img.height() >= 380,
            "{name}: {}x{}",
            img.width(),
            img.height()
        );
        // Not blank: the 3D view (right of the panel) holds many distinct colours.
        let mut colours = std::collections::HashSet::new();
        for (x, y, p) in img.enumerate_pixels() {
            if x > img.width() / 2 && y % 4 == 0 && x % 4 == 0 {
                colours.insert(p.0);
            }
        }
        assert!(
            colours.len() > 50,
            "{name}: only {} colours in the 3D view",
            colours.len()
        );
    }
}

/// Started without `XDG_RUNTIME_DIR` (a container, ssh), `tbn render` says nothing about
/// it: Mesa's device-selection layer, where installed, made libwayland print "error:
/// XDG_RUNTIME_DIR is invalid or not set in the environment." twice per run. The private
/// directory made for it is gone afterwards, also after `--help` (clap exits at once).
#[test]
fn render_without_a_runtime_dir_prints_no_wayland_error_and_leaves_nothing() {
    let dir = scratch("runtime-dir");
    let out = dir.join("r.png");
    let _ = std::fs::remove_file(&out);
    let help = ["--help"].map(String::from).to_vec();
    let render = ["render", "--size", "32x32", "--out"]
        .map(String::from)
        .into_iter()
        .chain([out.display().to_string()])
        .collect();
    for args in [help, render] {
        let child = Command::new(env!("CARGO_BIN_EXE_tbn"))
            .args(&args)
            .env_remove("XDG_RUNTIME_DIR")
            .env_remove("NODEVICE_SELECT")
            .env_remove("WAYLAND_DISPLAY")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("tbn runs");
        let left = std::env::temp_dir().join(format!("tbn-runtime-{}-0", child.id()));
        let o = child.wait_with_output().expect("tbn ends");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{args:?}: {stderr}");
        assert!(!stderr.contains("XDG_RUNTIME_DIR"), "{args:?}: {stderr}");
        assert!(!left.exists(), "{args:?} left {}", left.display());
    }
}

/// The mean absolute difference, per channel, of two same-sized PNGs (in 1/255).
fn mean_difference(a: &Path, b: &Path) -> f64 {
    let a = image::open(a).expect("a PNG").to_rgb8();
    let b = image::open(b).expect("a PNG").to_rgb8();
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| u64::from(x.abs_diff(*y)))
        .sum();
    sum as f64 / a.as_raw().len() as f64
}

/// What gltfpack users ship: ToyCar after `gltfpack -cc` (quantized attributes,
/// meshopt-compressed buffers, both required extensions) is checked and renders like the
/// original, within 4/255 on average in `lit` at 512 × 512. Needs the shared assets and
/// the node tools (`cargo xtask test` installs them); skipped with a notice without.
#[test]
fn toycar_packed_by_gltfpack_checks_and_renders_like_the_original() {
    let out = scratch("gltfpack");
    let Some(packed) = tbn_test_assets::toycar_packed_or_skip(&out) else {
        return;
    };
    let Some(dir) = assets() else { return };
    let original = dir.join("ToyCar/glTF/ToyCar.gltf");
    // The file really is what the issue is about.
    let bytes = std::fs::read(&packed).expect("packed file");
    let text = String::from_utf8_lossy(&bytes);
    for ext in ["EXT_meshopt_compression", "KHR_mesh_quantization"] {
        assert!(text.contains(ext), "gltfpack wrote no {ext}");
    }
    // It opens: exit 0 or 1 (findings: gltfpack's default 12-bit UVs give some triangles
    // zero UV area), never 2 (cannot load).
    let o = tbn(&["check", packed.to_str().unwrap()], &out);
    let report = stdout(&o);
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{report}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        report.contains("1 mesh, 3 primitives, 3 materials"),
        "{report}"
    );
    let render = |file: &Path, png: &Path| {
        let o = tbn(
            &[
                "render",
                file.to_str().unwrap(),
                "--view",
                "lit",
                "--size",
                "512x512",
                "--force",
                "--out",
                png.to_str().unwrap(),
            ],
            &out,
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let (a, b) = (out.join("original.png"), out.join("packed.png"));
    render(&original, &a);
    render(&packed, &b);
    let mean = mean_difference(&a, &b);
    eprintln!("ToyCar vs gltfpack -cc, lit 512x512: mean difference {mean:.3}/255");
    assert!(mean < 4.0, "mean difference {mean:.3}/255");
    // A blank pair would agree too: the car covers a good part of the frame.
    let img = image::open(&a).expect("a PNG").to_rgb8();
    let bg = *img.get_pixel(0, 0);
    let drawn = img.pixels().filter(|p| **p != bg).count();
    assert!(drawn > 512 * 512 / 10, "{drawn} pixels drawn");
}
