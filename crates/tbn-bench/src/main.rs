//! `tbn-bench`: speed and accuracy of every tangent method, side by side, in one run.
//!
//! ```text
//! tbn-bench run [--quick] [--json PATH] [--readme]   measure (release build!)
//! tbn-bench readme [--check]                         README table and plot from the JSON
//! tbn-bench targets [RESULTS.json]                   which targets a run met (fails on a miss)
//! ```
//!
//! Run through `cargo xtask bench`, which builds in release mode.

mod alloc;
mod bandwidth;
mod frame_times;
mod generator;
mod meshes;
mod metrics;
mod peers;
mod report;
mod targets;

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use tbn_core::{Precision, TangentMethod};

use generator::{Generator, Output, Timing, Variant};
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
    /// One thread's copy bandwidth, bytes per second (read + write), the denominator of
    /// [`Row::bandwidth_floor_ms`].
    #[serde(default)]
    pub copy_bandwidth_bytes_per_s: Option<f64>,
    /// How long a multi-thread row's threads spun, untimed, before each timed call
    /// ([`generator::MULTI_THREAD_WARM_UP`]); null for runs made before there was one.
    #[serde(default)]
    pub multi_thread_warm_up_ms: Option<f64>,
    /// Frame cost of the renderer's plain and normal-mapped pipelines (null without an
    /// adapter).
    #[serde(default)]
    pub render: Option<frame_times::RenderBench>,
    /// The inspector's frame time under Xvfb (empty without the `tbn` release binary,
    /// Xvfb or an adapter).
    #[serde(default)]
    pub inspector: Vec<frame_times::InspectorBench>,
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
    /// Generator, by its name: one of our methods (Lengyel's weighting included),
    /// `mikktspace-corners`, or a peer (`mikktspace-c`, `meshopt-compatible`, `meshopt`).
    pub method: Generator,
    /// `f32` or `f64`.
    pub precision: String,
    /// Rayon threads.
    pub threads: usize,
    /// Runs timed after one warm-up.
    pub runs: usize,
    /// Median wall time, ms.
    pub median_ms: f64,
    /// Each timed round's wall time, ms, in round order (every row of a mesh is timed
    /// once per round, so two rows' times pair up round by round; empty in files written
    /// before they were kept).
    #[serde(default)]
    pub round_ms: Vec<f64>,
    /// Million triangles per second at the median.
    pub mtri_per_s: f64,
    /// Peak bytes allocated during one call above what was live before it (the result
    /// included); meshoptimizer's allocations are routed through the same counter. Null
    /// for the C MikkTSpace, whose `malloc` calls the counting allocator cannot see.
    pub peak_extra_bytes: Option<usize>,
    /// Size of the output tangent buffer (one `Vec4` per original vertex), for the memory
    /// target.
    pub output_tangent_bytes: usize,
    /// Against the C MikkTSpace (null for the reference itself).
    pub vs_reference: Option<VsReference>,
    /// Against the analytic frame (null where the mesh is not analytic).
    pub vs_analytic: Option<VsAnalytic>,
    /// Shading error p99, degrees: against the analytic frame where there is one, else
    /// against the reference.
    pub shading_deg_p99: Option<f32>,
    /// For rows with threads > 1: whether the output equals the one-thread output bit for bit.
    pub bitwise_equal_to_one_thread: Option<bool>,
    /// For seed and Lengyel: the memory-bandwidth floor of this mesh, ms (the bytes every
    /// per-vertex method must touch ÷ the measured copy bandwidth; see `bandwidth.rs`).
    #[serde(default)]
    pub bandwidth_floor_ms: Option<f64>,
    /// Minor page faults per timed call, on average, process-wide (pages the call got
    /// fresh from the kernel; see `alloc::minor_faults`). Null where they cannot be
    /// counted, and in files written before they were.
    #[serde(default)]
    pub minor_faults_per_call: Option<f64>,
}

fn machine() -> Machine {
    let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let cpu = cpu_description(&cpuinfo);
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

/// The CPU as `/proc/cpuinfo` names it (its first processor), with its family and model
/// and whether it has AVX2 and AVX-512: one model name covers CPUs of several
/// generations (this VM's "AMD EPYC" has been a Zen 1 and a CPU with AVX-512, a Zen 4 or
/// later), whose speeds and whose ratios between scalar and vector code differ, and the
/// hot loops run an AVX2 copy where the CPU has it. "unknown" where the file says nothing.
fn cpu_description(cpuinfo: &str) -> String {
    let field = |name: &str| {
        cpuinfo
            .lines()
            .take_while(|l| !l.trim().is_empty())
            .find_map(|l| l.split_once(':').filter(|(k, _)| k.trim() == name))
            .map(|(_, v)| v.trim().to_owned())
    };
    let Some(model_name) = field("model name") else {
        return "unknown".into();
    };
    let mut parts = vec![model_name];
    if let (Some(family), Some(model)) = (field("cpu family"), field("model")) {
        parts.push(format!("family {family} model {model}"));
    }
    if let Some(flags) = field("flags") {
        let has = |f: &str| flags.split_whitespace().any(|x| x == f);
        parts.push(
            match (has("avx2"), has("avx512f")) {
                (true, true) => "AVX2 and AVX-512",
                (true, false) => "AVX2, no AVX-512",
                (false, _) => "no AVX2",
            }
            .into(),
        );
    }
    parts.join(", ")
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

/// Whether a variant runs on a mesh of `tris` triangles: above twice the main size only
/// the scaling rows (our MikkTSpace, the peers' MikkTSpace and the seed), to keep the
/// full run short.
fn runs_at(v: Variant, tris: usize, main_size: usize) -> bool {
    tris <= main_size * 2
        || (v.precision == Precision::F32
            && matches!(
                v.generator,
                Generator::Ours(TangentMethod::MikkTSpace | TangentMethod::Seed)
                    | Generator::Peer(peers::Peer::MikkTSpaceC | peers::Peer::MeshoptCompatible)
            ))
}

fn run(quick: bool) -> Result<Results> {
    let (meshes, main_size) = bench_meshes(quick);
    let bandwidth = bandwidth::copy_bandwidth();
    eprintln!(
        "bench: copy bandwidth {:.2} GB/s (one thread, read + write)",
        bandwidth / 1e9
    );
    let mut rows = Vec::new();
    for mesh in &meshes {
        let tris = mesh.primitive.triangle_count();
        // Nine timed rounds on the large meshes (about 4 s a round at 1M triangles, 8 s at
        // 4M); 21 where they are cheap (a round of the small meshes takes about a second).
        // This 2-core VM's contention comes in spells of seconds to minutes, which can
        // double every time: more rounds spread a row's calls over more of them (with five,
        // two slow rounds in a row moved the medians). 9 in a quick run.
        let runs = match (tris >= 200_000, quick) {
            (true, _) => 9,
            (false, true) => 9,
            (false, false) => 21,
        };
        let reference = generator::generate(
            mesh,
            Variant {
                generator: Generator::REFERENCE,
                precision: Precision::F32,
                threads: 1,
            },
        )?;
        let variants: Vec<Variant> = generator::variants()
            .into_iter()
            .filter(|&v| runs_at(v, tris, main_size))
            .collect();
        // The rows' accuracy comes from each variant's warm-up output, their times from
        // the interleaved rounds after.
        let mut one_thread_mikk: Option<Output> = None;
        let mut pending: Vec<Row> = Vec::with_capacity(variants.len());
        let inspect = |k: usize, out: Output| -> Result<()> {
            let v = variants[k];
            let is_mikk = v.generator == Generator::Ours(TangentMethod::MikkTSpace);
            let bitwise = match (&one_thread_mikk, is_mikk) {
                (Some(one), true) => Some(one.bitwise_eq(&out)),
                _ => None,
            };
            let untimed = Timing {
                runs,
                median_ms: f64::NAN,
                round_ms: Vec::new(),
                peak: 0,
                faults_per_call: None,
            };
            pending.push(row(mesh, v, &untimed, &out, &reference, bitwise));
            if is_mikk && one_thread_mikk.is_none() {
                one_thread_mikk = Some(out);
            }
            Ok(())
        };
        let timings = generator::measure_interleaved(mesh, &variants, runs, inspect)?;
        for ((mut row, timing), v) in pending.into_iter().zip(timings).zip(&variants) {
            row.median_ms = timing.median_ms;
            row.round_ms = timing.round_ms;
            row.mtri_per_s = tris as f64 / timing.median_ms / 1e3;
            row.peak_extra_bytes = row.peak_extra_bytes.map(|_| timing.peak);
            row.minor_faults_per_call = timing.faults_per_call;
            if matches!(
                v.generator,
                Generator::Ours(TangentMethod::Seed | TangentMethod::Lengyel(_))
            ) {
                row.bandwidth_floor_ms = Some(bandwidth::floor_ms(&mesh.primitive, bandwidth));
            }
            log_row(&row);
            rows.push(row);
        }
    }
    Ok(Results {
        machine: machine(),
        quick,
        results: rows,
        copy_bandwidth_bytes_per_s: Some(bandwidth),
        multi_thread_warm_up_ms: Some(generator::MULTI_THREAD_WARM_UP.as_secs_f64() * 1e3),
        render: frame_times::render_bench(),
        inspector: frame_times::inspector_bench(),
    })
}

/// A measurement's row: its timing and the accuracy of its frames `f`.
fn row(
    mesh: &BenchMesh,
    v: Variant,
    timing: &Timing,
    f: &Output,
    reference: &Output,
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
            |c| Some(f.corner(idx, c)),
            |c| e[idx[c] as usize],
        ),
        None => metrics::shading_p99(
            idx.len(),
            |c| normals[idx[c] as usize],
            |c| Some(f.corner(idx, c)),
            |c| Some(reference.corner(idx, c)),
        ),
    };
    let is_reference = v.generator == Generator::REFERENCE;
    // The C MikkTSpace allocates with malloc, which the counting allocator cannot see.
    let peak_counted = v.generator != Generator::Peer(peers::Peer::MikkTSpaceC);
    Row {
        mesh: mesh.name.into(),
        triangles: tris,
        method: v.generator,
        precision: match v.precision {
            Precision::F32 => "f32".into(),
            Precision::F64 => "f64".into(),
        },
        threads: v.threads,
        runs: timing.runs,
        median_ms: timing.median_ms,
        round_ms: timing.round_ms.clone(),
        mtri_per_s: tris as f64 / timing.median_ms / 1e3,
        peak_extra_bytes: peak_counted.then_some(timing.peak),
        output_tangent_bytes: mesh.primitive.vertex_count() * 16,
        vs_reference: (!is_reference).then(|| metrics::vs_reference(f, reference, idx)),
        vs_analytic,
        shading_deg_p99: Some(shading),
        bitwise_equal_to_one_thread: bitwise,
        bandwidth_floor_ms: None,
        minor_faults_per_call: None,
    }
}

fn log_row(row: &Row) {
    let floor = row.bandwidth_floor_ms.map_or(String::new(), |f| {
        format!("  floor {f:.2} ms ({:.1}× floor)", row.median_ms / f)
    });
    let faults = row
        .minor_faults_per_call
        .map_or(String::new(), |f| format!("  {f:.0} faults/call"));
    eprintln!(
        "{:<17} {:>8} {:<22} {:<4} {}t {:>10.2} ms {:>8.2} Mtri/s  peak {}{floor}{faults}",
        row.mesh,
        row.triangles,
        row.method.name(),
        row.precision,
        row.threads,
        row.median_ms,
        row.mtri_per_s,
        row.peak_extra_bytes
            .map_or("not counted".into(), |b| format!(
                "{:>7.1} MB",
                b as f64 / 1e6
            ))
    );
}

fn repo_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The committed results the README is made from.
fn results_path() -> PathBuf {
    repo_root().join("crates/tbn-bench/results.json")
}

/// A saved run, read and checked against the schema.
fn load_results(path: &std::path::Path) -> Result<Results> {
    let json =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&json)
        .with_context(|| format!("{} does not match the schema", path.display()))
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

/// `profile GENERATOR[@THREADS][,…] [MESH] [TRIANGLES] [RUNS] [THREADS]`: runs generators on
/// one mesh (`torus`, `torus-mirrored`, `sphere`, `torus-degenerate`, `torus-shuffled` or `toycar`; default
/// the 1M-triangle torus) `RUNS` times, for `perf record` or `valgrind --tool=callgrind`,
/// and prints each one's timing, page faults, agreement with the C MikkTSpace and a digest
/// of its output's bits (equal digests: two builds give the same bits). One generator's
/// calls follow one another; several are timed in `run`'s interleaved rounds, and each
/// after the first gets its speed ratio to the first, paired round by round. A name may
/// carry a thread count (`mikktspace@2`; else `THREADS`), and `bench` names every row of
/// `run` (see [`profile_variants`]).
fn profile(args: &[String]) -> Result<()> {
    let names = args.first().context("profile needs a generator name")?;
    let arg = |i: usize, default: usize| -> Result<usize> {
        args.get(i).map_or(Ok(default), |a| {
            a.parse().with_context(|| format!("not a number: {a}"))
        })
    };
    let mesh_name = args.get(1).map_or("torus", String::as_str);
    let tris = arg(2, 1_000_000)?;
    let runs = arg(3, 5)?;
    let threads = arg(4, 1)?;
    let mesh = match mesh_name {
        "torus" => meshes::torus(tris, false),
        "torus-mirrored" => meshes::torus(tris, true),
        "sphere" => meshes::sphere(tris),
        "torus-degenerate" => meshes::degenerate(tris),
        "torus-shuffled" => meshes::shuffled(tris),
        "toycar" => meshes::toycar().context("ToyCar not found (set TBN_ASSETS)")?,
        other => bail!("unknown mesh {other}"),
    };
    let variants = profile_variants(names, threads)?;
    let mut outputs = Vec::with_capacity(variants.len());
    let timings = match variants.as_slice() {
        [v] => {
            let (timing, out) = generator::measure(&mesh, *v, runs)?;
            outputs.push(out);
            vec![timing]
        }
        _ => generator::measure_interleaved(&mesh, &variants, runs, |_, out| {
            outputs.push(out);
            Ok(())
        })?,
    };
    let reference = generator::generate(
        &mesh,
        Variant {
            generator: Generator::REFERENCE,
            precision: Precision::F32,
            threads,
        },
    )?;
    let tris = mesh.primitive.triangle_count();
    for (k, ((v, timing), out)) in variants.iter().zip(&timings).zip(&outputs).enumerate() {
        let vs = metrics::vs_reference(out, &reference, &mesh.primitive.indices);
        let versus_first = (k > 0)
            .then(|| report::round_ratio_with_spread(&timing.round_ms, &timings[0].round_ms))
            .flatten()
            .map_or(String::new(), |r| {
                format!(
                    "; {r} as fast as {} in the same rounds",
                    variants[0].generator.name()
                )
            });
        eprintln!(
            "{}{} on {} ({tris} triangles, {} threads): median {:.2} ms of {runs}, {:.2} \
             Mtri/s, peak extra {:.1} MB ({:.2}× output), {} minor page faults per call; vs C: \
             max {:.2e}°, w mismatch {:.4} %; digest {:016x}{versus_first}",
            v.generator.name(),
            if v.precision == Precision::F64 {
                " (f64)"
            } else {
                ""
            },
            mesh.name,
            v.threads,
            timing.median_ms,
            tris as f64 / timing.median_ms / 1e3,
            timing.peak as f64 / 1e6,
            timing.peak as f64 / (mesh.primitive.vertex_count() * 16) as f64,
            timing
                .faults_per_call
                .map_or("uncounted".into(), |f| format!("{f:.0}")),
            vs.angle_deg_max,
            100.0 * vs.w_mismatch_fraction,
            out.digest(&mesh.primitive.indices)
        );
    }
    Ok(())
}

/// `profile`'s variants from its list of names, each `NAME` or `NAME@THREADS` (`threads`
/// where no count is given), f32; `bench` stands for every row the bench times on a mesh,
/// in the bench's order (f64 rows and the 2-thread row included), less those named before
/// it, so that `meshopt-compatible,bench` times the bench's rounds with the ratios to
/// meshoptimizer.
fn profile_variants(names: &str, threads: usize) -> Result<Vec<Variant>> {
    let mut variants: Vec<Variant> = Vec::new();
    let same = |a: &Variant, b: &Variant| {
        a.generator == b.generator && a.precision == b.precision && a.threads == b.threads
    };
    for name in names.split(',') {
        if name == "bench" {
            for v in generator::variants() {
                if !variants.iter().any(|w| same(w, &v)) {
                    variants.push(v);
                }
            }
            continue;
        }
        let (name, count) = match name.split_once('@') {
            Some((name, count)) => (
                name,
                count
                    .parse()
                    .with_context(|| format!("not a thread count: {count}"))?,
            ),
            None => (name, threads),
        };
        let generator =
            Generator::from_name(name).with_context(|| format!("unknown generator {name}"))?;
        variants.push(Variant {
            generator,
            precision: Precision::F32,
            threads: count,
        });
    }
    Ok(variants)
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
            let verdicts = targets::check(&results);
            eprint!("\n{}", targets::table(&verdicts));
            eprintln!(
                "bench: {} of {} targets missed",
                targets::missed(&verdicts),
                verdicts.len()
            );
            Ok(())
        }
        Some("targets") => {
            let path = args.get(1).map_or_else(results_path, PathBuf::from);
            let verdicts = targets::check(&load_results(&path)?);
            eprint!("{}", targets::table(&verdicts));
            let missed = targets::missed(&verdicts);
            if missed > 0 {
                bail!(
                    "{missed} of {} targets missed in {}",
                    verdicts.len(),
                    path.display()
                );
            }
            eprintln!("bench: every target holds in {}", path.display());
            Ok(())
        }
        Some("profile") => profile(&args[1..]),
        Some("readme") => write_readme(&load_results(&results_path())?, has("--check")),
        _ => {
            eprintln!(
                "usage: tbn-bench run [--quick] [--json PATH] [--readme] | readme [--check] \
                 | targets [RESULTS.json] | profile GENERATOR[@THREADS][,…] [MESH] [TRIANGLES] [RUNS] [THREADS]"
            );
            bail!("unknown command")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Precision, Variant, cpu_description, generator, profile_variants};

    /// The first processor's fields, read by name (not by prefix: "model" is also the
    /// start of "model name"), and its vector extensions from its flags.
    #[test]
    fn cpu_description_names_family_model_and_vector_extensions() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let zen1 = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 1\n\
                    model name\t: AMD EPYC\nflags\t\t: fpu sse2 avx fma avx2 bmi2\n\n\
                    processor\t: 1\ncpu family\t: 25\nmodel\t\t: 17\nmodel name\t: Other\n";
        assert_eq!(
            cpu_description(zen1),
            "AMD EPYC, family 23 model 1, AVX2, no AVX-512"
        );
        let zen4 = "cpu family\t: 25\nmodel\t\t: 17\nmodel name\t: AMD EPYC\n\
                    flags\t\t: sse2 avx2 avx512f avx512vl\n";
        assert_eq!(
            cpu_description(zen4),
            "AMD EPYC, family 25 model 17, AVX2 and AVX-512"
        );
        // Flags are whole words: "avx512fake" is not "avx512f", "avx" is not "avx2".
        let old = "model name\t: Old\nflags\t\t: sse2 avx avx512fake\n";
        assert_eq!(cpu_description(old), "Old, no AVX2");
        assert_eq!(cpu_description(""), "unknown");
    }

    /// `bench` expands to every row of the bench once, in its order, after the rows named
    /// before it; `@N` sets a row's threads; a bad count or name is an error.
    #[test]
    fn profile_names_the_bench_rows_and_thread_counts() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let all = generator::variants();
        let got = profile_variants("meshopt-compatible,bench", 1).expect("valid names");
        assert_eq!(got.len(), all.len());
        assert_eq!(got[0].generator.name(), "meshopt-compatible");
        let key = |v: &Variant| (v.generator.name(), v.precision == Precision::F64, v.threads);
        let rest: Vec<_> = all
            .iter()
            .filter(|v| v.generator.name() != "meshopt-compatible")
            .map(key)
            .collect();
        assert_eq!(got[1..].iter().map(key).collect::<Vec<_>>(), rest);
        assert!(
            all.iter()
                .any(|v| v.threads == 2 && key(v).0 == "mikktspace")
        );
        let two = profile_variants("mikktspace@2,seed", 3).expect("valid names");
        assert_eq!(
            two.iter().map(key).collect::<Vec<_>>(),
            [("mikktspace", false, 2), ("seed", false, 3)]
        );
        assert!(profile_variants("mikktspace@two", 1).is_err());
        assert!(profile_variants("nonesuch", 1).is_err());
    }
}
