//! `tbn-bench`: speed and accuracy of every tangent method, side by side, in one run.
//!
//! ```text
//! tbn-bench run [--quick] [--json PATH] [--readme]   measure (release build!)
//! tbn-bench readme [--check]                         README table and plot from the JSON
//! ```
//!
//! Run through `cargo xtask bench`, which builds in release mode.

mod alloc;
mod meshes;
mod metrics;
mod report;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use tbn_core::{FaceWeighting, Precision, TangentFrames, TangentMethod, TangentOptions};

use meshes::BenchMesh;
use metrics::{VsAnalytic, VsReference};

#[global_allocator]
static ALLOC: alloc::Counting = alloc::Counting;

/// The whole run.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Results {
    /// Where it ran.
    pub machine: Machine,
    /// `--quick` or the full set.
    pub quick: bool,
    /// One row per (mesh, method, precision, threads).
    pub results: Vec<Row>,
    /// Frame cost of the renderer's plain and normal-mapped pipelines (null without an
    /// adapter).
    #[serde(default)]
    pub render: Option<RenderBench>,
    /// The inspector's frame time under Xvfb (empty without the `tbn` release binary,
    /// Xvfb or an adapter).
    #[serde(default)]
    pub inspector: Vec<InspectorBench>,
}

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
fn inspector_bench() -> Vec<InspectorBench> {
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

fn render_bench() -> Option<RenderBench> {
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

/// The machine, so numbers are compared only with numbers from the same one.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Machine {
    /// CPU model.
    pub cpu: String,
    /// Logical cores.
    pub cores: usize,
    /// OS.
    pub os: String,
    /// Date of the run (UTC, from the system clock).
    pub date: String,
}

/// One measurement.
#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
pub struct Row {
    /// Mesh name.
    pub mesh: String,
    /// Triangles.
    pub triangles: usize,
    /// Method, by its name (Lengyel's weighting included).
    pub method: TangentMethod,
    /// `f32` or `f64`.
    pub precision: String,
    /// Rayon threads.
    pub threads: usize,
    /// Runs timed after one warm-up.
    pub runs: usize,
    /// Median wall time, ms.
    pub median_ms: f64,
    /// Million triangles per second at the median.
    pub mtri_per_s: f64,
    /// Peak bytes allocated during one call above what was live before it (the result
    /// included).
    pub peak_extra_bytes: usize,
    /// Size of the output tangent buffer (one `Vec4` per original vertex), for the memory
    /// target.
    pub output_tangent_bytes: usize,
    /// Against the reference (null for the reference itself).
    pub vs_reference: Option<VsReference>,
    /// Against the analytic frame (null where the mesh is not analytic).
    pub vs_analytic: Option<VsAnalytic>,
    /// Shading error p99, degrees: against the analytic frame where there is one, else
    /// against the reference.
    pub shading_deg_p99: Option<f32>,
    /// For rows with threads > 1: whether the output equals the one-thread output bit for bit.
    pub bitwise_equal_to_one_thread: Option<bool>,
}

#[derive(Clone, Copy)]
struct Variant {
    method: TangentMethod,
    precision: Precision,
    threads: usize,
}

fn variants() -> Vec<Variant> {
    let mut v = Vec::new();
    let one = |method, precision, threads| Variant {
        method,
        precision,
        threads,
    };
    for p in [Precision::F32, Precision::F64] {
        v.push(one(TangentMethod::Seed, p, 1));
        for w in [
            FaceWeighting::Uniform,
            FaceWeighting::Area,
            FaceWeighting::Angle,
        ] {
            v.push(one(TangentMethod::Lengyel(w), p, 1));
        }
    }
    v.push(one(TangentMethod::MikkTSpace, Precision::F32, 1));
    v.push(one(TangentMethod::MikkTSpace, Precision::F32, 2));
    v.push(one(TangentMethod::MikkTSpaceReference, Precision::F32, 1));
    v.push(one(TangentMethod::Basis, Precision::F32, 1));
    v
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("thread pool")
}

fn generate(mesh: &BenchMesh, v: Variant) -> Result<TangentFrames> {
    let options = TangentOptions {
        method: v.method,
        uv_set: 0,
        precision: v.precision,
    };
    tbn_core::generate(&mesh.primitive, &options).map_err(Into::into)
}

fn measure(mesh: &BenchMesh, v: Variant, runs: usize) -> Result<(f64, usize, TangentFrames)> {
    let pool = pool(v.threads)?;
    pool.install(|| -> Result<_> {
        // Warm-up, and the memory measurement.
        let (f, peak) = alloc::peak_extra(|| generate(mesh, v));
        let mut frames = f?;
        let mut times = Vec::with_capacity(runs);
        for _ in 0..runs {
            drop(frames);
            let t = Instant::now();
            frames = generate(mesh, v)?;
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        Ok((times[times.len() / 2], peak, frames))
    })
}

fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".into());
    let date = std::process::Command::new("date")
        .args(["-u", "+%Y-%m-%d"])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_default();
    Machine {
        cpu,
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        os: std::env::consts::OS.into(),
        date,
    }
}

/// The benchmark's meshes, and the size of the main one.
fn bench_meshes(quick: bool) -> (Vec<BenchMesh>, usize) {
    let sizes: &[usize] = if quick {
        &[10_000, 64_000, 256_000]
    } else {
        &[10_000, 100_000, 1_000_000, 4_000_000]
    };
    let main_size = if quick { 256_000 } else { 1_000_000 };
    let mut meshes: Vec<BenchMesh> = Vec::new();
    for &n in sizes {
        meshes.push(meshes::torus(n, false));
    }
    for &n in sizes {
        meshes.push(meshes::sphere(n));
    }
    meshes.push(meshes::torus(main_size, true));
    meshes.push(meshes::degenerate(if quick { 64_000 } else { 100_000 }));
    match meshes::toycar() {
        Some(m) => meshes.push(m),
        None => eprintln!("bench: ToyCar not found (set TBN_ASSETS); skipped"),
    }
    (meshes, main_size)
}

fn run(quick: bool) -> Result<Results> {
    let (meshes, main_size) = bench_meshes(quick);
    let mut rows = Vec::new();
    for mesh in &meshes {
        let tris = mesh.primitive.triangle_count();
        // At least five timed runs; nine where they are cheap.
        let runs = if tris >= 200_000 { 5 } else { 9 };
        let reference = generate(
            mesh,
            Variant {
                method: TangentMethod::MikkTSpaceReference,
                precision: Precision::F32,
                threads: 1,
            },
        )?;
        let mut one_thread_mikk: Option<TangentFrames> = None;
        for v in variants() {
            // Sizes between the main one and the largest only time our MikkTSpace, the
            // reference and the seed (the scaling rows), to keep the full run short.
            let scaling_only = tris > main_size * 2;
            if scaling_only
                && (v.precision == Precision::F64
                    || !matches!(
                        v.method,
                        TangentMethod::MikkTSpace
                            | TangentMethod::MikkTSpaceReference
                            | TangentMethod::Seed
                    ))
            {
                continue;
            }
            let (median_ms, peak, f) = measure(mesh, v, runs)?;
            let bitwise = if v.method == TangentMethod::MikkTSpace {
                match &one_thread_mikk {
                    None => {
                        one_thread_mikk = Some(f.clone());
                        None
                    }
                    Some(one) => Some(one.tangents == f.tangents && one.indices == f.indices),
                }
            } else {
                None
            };
            let timing = Timing {
                runs,
                median_ms,
                peak,
            };
            let row = row(mesh, v, timing, &f, &reference, bitwise);
            eprintln!(
                "{:<17} {:>8} {:<22} {:<4} {}t {:>10.2} ms {:>8.2} Mtri/s  peak {:>7.1} MB",
                row.mesh,
                row.triangles,
                v.method.to_string(),
                row.precision,
                row.threads,
                row.median_ms,
                row.mtri_per_s,
                row.peak_extra_bytes as f64 / 1e6
            );
            rows.push(row);
        }
    }
    Ok(Results {
        machine: machine(),
        quick,
        results: rows,
        render: render_bench(),
        inspector: inspector_bench(),
    })
}

/// How one variant ran.
struct Timing {
    runs: usize,
    median_ms: f64,
    peak: usize,
}

/// A measurement's row: its timing and the accuracy of its frames `f`.
fn row(
    mesh: &BenchMesh,
    v: Variant,
    timing: Timing,
    f: &TangentFrames,
    reference: &TangentFrames,
    bitwise: Option<bool>,
) -> Row {
    let tris = mesh.primitive.triangle_count();
    let idx = &mesh.primitive.indices;
    let normals = &mesh.primitive.normals;
    let vs_analytic = mesh.exact.as_ref().map(|e| metrics::vs_analytic(f, idx, e));
    let shading = match &mesh.exact {
        Some(e) => metrics::shading_p99(
            idx.len(),
            |c| normals[idx[c] as usize],
            |c| Some(f.corner(c)),
            |c| e[idx[c] as usize],
        ),
        None => metrics::shading_p99(
            idx.len(),
            |c| normals[idx[c] as usize],
            |c| Some(f.corner(c)),
            |c| Some(reference.corner(c)),
        ),
    };
    let is_reference = v.method == TangentMethod::MikkTSpaceReference;
    Row {
        mesh: mesh.name.into(),
        triangles: tris,
        method: v.method,
        precision: match v.precision {
            Precision::F32 => "f32".into(),
            Precision::F64 => "f64".into(),
        },
        threads: v.threads,
        runs: timing.runs,
        median_ms: timing.median_ms,
        mtri_per_s: tris as f64 / timing.median_ms / 1e3,
        peak_extra_bytes: timing.peak,
        output_tangent_bytes: mesh.primitive.vertex_count() * 16,
        vs_reference: (!is_reference).then(|| metrics::vs_reference(f, reference)),
        vs_analytic,
        shading_deg_p99: Some(shading),
        bitwise_equal_to_one_thread: bitwise,
    }
}

fn repo_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The committed results the README is made from.
fn results_path() -> PathBuf {
    repo_root().join("crates/tbn-bench/results.json")
}

fn write_readme(results: &Results, check: bool) -> Result<()> {
    let root = repo_root();
    let readme_path = root.join("README.md");
    let plot_path = root.join("docs/speed-vs-error.svg");
    let readme = std::fs::read_to_string(&readme_path).context("reading README.md")?;
    let new_readme = report::splice_readme(&readme, &report::table(results))?;
    let plot = report::plot_svg(results);
    if check {
        let old_plot = std::fs::read_to_string(&plot_path).unwrap_or_default();
        if new_readme != readme || old_plot != plot {
            bail!(
                "README.md's benchmark section or docs/speed-vs-error.svg is out of date with \
                 crates/tbn-bench/results.json: run `cargo xtask bench --readme`"
            );
        }
        eprintln!("bench: README table and plot match results.json");
        return Ok(());
    }
    std::fs::create_dir_all(root.join("docs"))?;
    std::fs::write(&readme_path, new_readme)?;
    std::fs::write(&plot_path, plot)?;
    eprintln!("bench: wrote README.md's table and {}", plot_path.display());
    Ok(())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let has = |f: &str| args.iter().any(|a| a == f);
    match args.first().map(String::as_str) {
        Some("run") => {
            if cfg!(debug_assertions) {
                eprintln!("bench: warning: a debug build; use `cargo xtask bench`");
            }
            let results = run(has("--quick"))?;
            let json = serde_json::to_string_pretty(&results)?;
            if let Some(i) = args.iter().position(|a| a == "--json") {
                let path = args.get(i + 1).context("--json needs a path")?;
                std::fs::write(path, &json).with_context(|| format!("writing {path}"))?;
            }
            if has("--readme") {
                std::fs::write(results_path(), &json)?;
                write_readme(&results, false)?;
            }
            eprint!("{}", report::table(&results));
            Ok(())
        }
        Some("readme") => {
            let path = results_path();
            let json = std::fs::read_to_string(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            let results: Results = serde_json::from_str(&json)
                .with_context(|| format!("{} does not match the schema", path.display()))?;
            write_readme(&results, has("--check"))
        }
        _ => {
            eprintln!("usage: tbn-bench run [--quick] [--json PATH] [--readme] | readme [--check]");
            bail!("unknown command")
        }
    }
}
