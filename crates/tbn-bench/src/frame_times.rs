//! Frame times: the renderer's plain and normal-mapped pipelines, and the inspector under
//! Xvfb.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::repo_root;

/// One configuration of the inspector, timed by `tbn --bench-frames` in a 1280×800 window
/// under Xvfb: everything a frame costs (egui layout, the 3D render on lavapipe, egui's
/// own rendering and the present).
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct InspectorBench {
    /// What was open, e.g. "ToyCar, T/B/N lines on every vertex".
    pub case: String,
    /// Window size.
    pub width: u32,
    /// Window size.
    pub height: u32,
    /// Frames timed.
    pub frames: u32,
    /// ms per frame.
    pub ms_per_frame: f64,
    /// 1000 / ms_per_frame.
    pub fps: f64,
}

/// Times `tbn --bench-frames` for the cases of [`InspectorBench`]. Needs
/// `target/release/tbn` (built by `cargo xtask bench`) and `xvfb-run`.
pub fn inspector_bench() -> Vec<InspectorBench> {
    let root = repo_root();
    let tbn = root.join("target/release/tbn");
    if !tbn.exists() {
        eprintln!("bench: inspector rows skipped: {} not built", tbn.display());
        return Vec::new();
    }
    let assets = tbn_test_assets::dir().ok();
    let toycar = assets.map(|d| d.join("ToyCar/glTF/ToyCar.gltf"));
    let mut cases: Vec<(String, Vec<String>)> = vec![("built-in scene".into(), vec![])];
    if let Some(car) = toycar.filter(|p| p.exists()) {
        let car = car.display().to_string();
        cases.push(("ToyCar".into(), vec![car.clone()]));
        cases.push((
            "ToyCar, T/B/N lines on every vertex".into(),
            vec![car.clone(), "--lines".into(), "1".into()],
        ));
        cases.push((
            "ToyCar, lines on every vertex + texture panel".into(),
            vec![car, "--lines".into(), "1".into(), "--texture-panel".into()],
        ));
    } else {
        eprintln!("bench: ToyCar not found (TBN_ASSETS): only the built-in scene is timed");
    }
    let (w, h, frames) = (1280u32, 800u32, 120u32);
    let mut out = Vec::new();
    for (case, args) in cases {
        let output = std::process::Command::new("xvfb-run")
            .args(["-a", "-s", &format!("-screen 0 {w}x{h}x24")])
            .arg(&tbn)
            .args(["--size", &format!("{w}x{h}"), "--view", "lit"])
            .args(["--bench-frames", &frames.to_string()])
            .args(&args)
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("WAYLAND_SOCKET")
            .output();
        let stdout = match output {
            Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
            Ok(o) => {
                eprintln!(
                    "bench: inspector {case}: failed: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
                continue;
            }
            Err(e) => {
                eprintln!("bench: inspector rows skipped: cannot run xvfb-run: {e}");
                return out;
            }
        };
        // "{n} frames at {w}x{h}: {ms} ms/frame ({fps} frames/s)"
        let ms = stdout
            .split(": ")
            .nth(1)
            .and_then(|t| t.split(' ').next())
            .and_then(|t| t.parse::<f64>().ok());
        let Some(ms) = ms else {
            eprintln!("bench: inspector {case}: unexpected output {stdout:?}");
            continue;
        };
        eprintln!(
            "bench: inspector {case}: {ms:.2} ms/frame ({:.1} fps)",
            1e3 / ms
        );
        out.push(InspectorBench {
            case,
            width: w,
            height: h,
            frames,
            ms_per_frame: ms,
            fps: 1e3 / ms,
        });
    }
    out
}

/// The renderer on the built-in scene: the plain pipeline (interpolated normal) against the
/// normal-mapped one (the assignment's tangent-space shading), same camera and size.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct RenderBench {
    /// The adapter, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    pub adapter: String,
    /// Frame size.
    pub width: u32,
    /// Frame size.
    pub height: u32,
    /// Frames timed after a warm-up.
    pub frames: u32,
    /// ms per frame, plain.
    pub plain_ms: f64,
    /// ms per frame, normal-mapped.
    pub normal_mapped_ms: f64,
    /// normal_mapped_ms / plain_ms.
    pub ratio: f64,
}

pub fn render_bench() -> Option<RenderBench> {
    use tbn_render::{Camera, RenderOptions, Renderer, UploadOptions, View};
    let mut r = match Renderer::new_headless() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("bench: render rows skipped: {e}");
            return None;
        }
    };
    let gpu = r
        .upload(&tbn_render::default_scene(), &UploadOptions::default())
        .ok()?;
    let camera = Camera::orbit(gpu.bounds, 30f32.to_radians(), 20f32.to_radians(), 2.8);
    let (w, h, frames) = (512, 512, 60);
    let target = r.target(w, h);
    let mut cost = |view| -> Option<f64> {
        let options = RenderOptions {
            view,
            ..Default::default()
        };
        r.render(&gpu, &camera, &options, &target);
        r.read(&target).ok()?;
        let t = Instant::now();
        for _ in 0..frames {
            r.render(&gpu, &camera, &options, &target);
        }
        // The read-back waits for every frame.
        r.read(&target).ok()?;
        Some(t.elapsed().as_secs_f64() * 1e3 / f64::from(frames))
    };
    let plain_ms = cost(View::LitFlat)?;
    let normal_mapped_ms = cost(View::Lit)?;
    let adapter = r.adapter_info().map(|a| a.name.clone()).unwrap_or_default();
    eprintln!(
        "bench: render {w}x{h} on {adapter}: plain {plain_ms:.2} ms, normal-mapped {normal_mapped_ms:.2} ms"
    );
    Some(RenderBench {
        adapter,
        width: w,
        height: h,
        frames,
        plain_ms,
        normal_mapped_ms,
        ratio: normal_mapped_ms / plain_ms,
    })
}
