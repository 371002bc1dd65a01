//! `cargo xtask fuzz [--seconds N] [--target NAME]`: seeds the corpora of the fuzz targets
//! in `fuzz/` and runs each in turn under cargo-fuzz (nightly), with libFuzzer's RSS limit
//! at 2 GB and a timeout per input. Inputs that fail are copied into
//! `fuzz/regressions/<target>/`, which the normal test suite replays on stable.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

/// The targets of `fuzz/Cargo.toml`, in the order they run.
const TARGETS: [&str; 5] = ["gltf", "obj", "normal_map", "tangents", "fix"];

/// libFuzzer's limits: RSS in MB, seconds per input, and the largest input (bytes).
const RSS_LIMIT_MB: u32 = 2048;
const TIMEOUT_S: u32 = 10;
const MAX_LEN: usize = 1 << 16;

/// A glTF seed's buffers are inlined only up to this size (bytes); larger assets are left
/// out (the fuzzer mutates small inputs faster).
const MAX_INLINED: usize = 1 << 16;

/// What one target's run did.
struct Run {
    target: &'static str,
    executions: u64,
    failures: Vec<PathBuf>,
}

pub fn fuzz(root: &Path, args: &[String]) -> Result<()> {
    let mut seconds = 60u64;
    let mut only: Option<String> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seconds" => {
                seconds = it
                    .next()
                    .context("--seconds needs a number")?
                    .parse()
                    .context("--seconds needs a whole number")?;
            }
            "--target" => only = Some(it.next().context("--target needs a name")?.clone()),
            other => bail!("unknown fuzz argument {other:?} (--seconds N, --target NAME)"),
        }
    }
    if let Some(t) = &only
        && !TARGETS.contains(&t.as_str())
    {
        bail!(
            "no fuzz target {t:?}; the targets are {}",
            TARGETS.join(", ")
        );
    }
    ensure_cargo_fuzz()?;
    let fuzz = root.join("fuzz");
    seed(&fuzz)?;
    // Built once, then run directly: editing the sources during a long run changes nothing.
    let ok = Command::new("cargo")
        .args(["+nightly", "fuzz", "build"])
        .current_dir(root)
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        bail!("cargo +nightly fuzz build failed");
    }
    let bin = fuzz.join("target").join(host_triple()?).join("release");
    let mut runs = Vec::new();
    for target in TARGETS
        .into_iter()
        .filter(|t| only.as_deref().is_none_or(|o| o == *t))
    {
        runs.push(run(&fuzz, &bin, target, seconds)?);
    }
    eprintln!("\nxtask fuzz: {seconds} s per target");
    let mut total = 0;
    for r in &runs {
        eprintln!(
            "  {:<12} {:>12} executions, {} failing inputs",
            r.target,
            r.executions,
            r.failures.len()
        );
        total += r.executions;
    }
    eprintln!("  {:<12} {total:>12} executions", "total");
    let failures: Vec<&PathBuf> = runs.iter().flat_map(|r| &r.failures).collect();
    if !failures.is_empty() {
        for f in &failures {
            eprintln!("kept as a regression input: {}", f.display());
        }
        bail!("{} failing inputs (see above)", failures.len());
    }
    Ok(())
}

/// Installs cargo-fuzz from crates.io when `cargo +nightly fuzz` is not there.
fn ensure_cargo_fuzz() -> Result<()> {
    let have = Command::new("cargo")
        .args(["+nightly", "fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        eprintln!("xtask: installing cargo-fuzz");
        let ok = Command::new("cargo")
            .args(["install", "cargo-fuzz", "--locked"])
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            bail!("cargo install cargo-fuzz failed");
        }
    }
    Ok(())
}

/// Runs one target for `seconds`; returns its executions and the failing inputs, which
/// are copied into `regressions/<target>/`.
fn run(fuzz: &Path, bin: &Path, target: &'static str, seconds: u64) -> Result<Run> {
    let corpus = fuzz.join("corpus").join(target);
    let artifacts = fuzz.join("artifacts").join(target);
    // Failing inputs of earlier runs are in regressions/ already: start empty, so that
    // every artifact after the run is this run's.
    let _ = std::fs::remove_dir_all(&artifacts);
    std::fs::create_dir_all(&artifacts)?;
    eprintln!("xtask: fuzzing {target} for {seconds} s");
    let output = Command::new(bin.join(target))
        .arg(&corpus)
        .arg(format!("-artifact_prefix={}/", artifacts.display()))
        .arg(format!("-max_total_time={seconds}"))
        .arg(format!("-rss_limit_mb={RSS_LIMIT_MB}"))
        .arg(format!("-malloc_limit_mb={RSS_LIMIT_MB}"))
        .arg(format!("-timeout={TIMEOUT_S}"))
        .arg(format!("-max_len={MAX_LEN}"))
        .arg("-print_final_stats=1")
        .output()
        .with_context(|| format!("running the {target} fuzzer"))?;
    let log = String::from_utf8_lossy(&output.stderr);
    let executions = log
        .lines()
        .filter_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
        .filter_map(|n| n.trim().parse::<u64>().ok())
        .sum();
    let mut failures = Vec::new();
    for artifact in listing(&artifacts) {
        let kept = fuzz
            .join("regressions")
            .join(target)
            .join(artifact.file_name().unwrap_or_default());
        std::fs::copy(&artifact, &kept)
            .with_context(|| format!("keeping {}", artifact.display()))?;
        failures.push(kept);
    }
    if !output.status.success() && failures.is_empty() {
        // Not a finding: the run itself failed (a build error, say).
        // cargo-fuzz prints the input with `Debug`: leave such lines out.
        let tail: Vec<&str> = log
            .lines()
            .filter(|l| l.len() < 400)
            .rev()
            .take(30)
            .collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        bail!("the {target} fuzzer failed:\n{}", tail.join("\n"));
    }
    Ok(Run {
        target,
        executions,
        failures,
    })
}

/// The host's target triple (cargo-fuzz builds for it, under `fuzz/target/<triple>/`).
fn host_triple() -> Result<String> {
    let out = Command::new("rustc").args(["+nightly", "-vV"]).output()?;
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .map(str::to_owned)
        .context("rustc -vV names no host")
}

fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// Writes the seed corpora: the kept regression inputs, tbn-test-assets' hand-written
/// lenient glTF files, and the shared assets (glTF with small buffers inlined, OBJ with
/// their MTL, 16 × 16 crops of the normal maps).
fn seed(fuzz: &Path) -> Result<()> {
    let corpus = fuzz.join("corpus");
    let mut add = |target: &str, name: &str, bytes: &[u8]| -> Result<()> {
        let dir = corpus.join(target);
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join(format!("seed-{name}")), bytes)
            .with_context(|| format!("writing seed {name}"))
    };
    for target in TARGETS {
        for f in listing(&fuzz.join("regressions").join(target)) {
            if f.file_name().is_some_and(|n| n != ".gitkeep") {
                let name = f
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned();
                add(target, &name, &std::fs::read(&f)?)?;
            }
        }
    }
    for (name, json) in tbn_test_assets::lenient::valid() {
        add("gltf", name, json.as_bytes())?;
        add("fix", name, json.as_bytes())?;
    }
    for b in tbn_test_assets::lenient::broken() {
        add("gltf", b.name, b.json.as_bytes())?;
    }
    // A tangents seed: arbitrary reads any bytes; these give a few small meshes.
    add(
        "tangents",
        "bytes",
        &(0u8..=255).cycle().take(2048).collect::<Vec<u8>>(),
    )?;
    let Ok(assets) = tbn_test_assets::dir() else {
        eprintln!("xtask: no shared assets: the corpora start from the fixtures alone");
        return Ok(());
    };
    for file in tbn_test_assets::FILES {
        let path = assets.join(file);
        let stem = file.replace(['/', ' '], "_");
        if file.ends_with(".gltf") {
            if let Some(inlined) = inline_buffers(&path)? {
                add("gltf", &stem, &inlined)?;
                add("fix", &stem, &inlined)?;
            }
        } else if file.ends_with(".obj") {
            let mut bytes = std::fs::read(&path)?;
            let mtl = path.with_extension("mtl");
            if let Ok(m) = std::fs::read(&mtl) {
                bytes.push(0);
                bytes.extend(m);
            }
            add("obj", &stem, &bytes)?;
        }
        normal_map_crops(&path, &stem, &mut add)?;
    }
    Ok(())
}

/// A `.gltf` with its external buffers as data URIs, if they are small enough.
fn inline_buffers(path: &Path) -> Result<Option<Vec<u8>>> {
    let mut doc: serde_json::Value = serde_json::from_slice(&std::fs::read(path)?)
        .with_context(|| format!("{} is not JSON", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut total = 0;
    if let Some(buffers) = doc.get_mut("buffers").and_then(|b| b.as_array_mut()) {
        for b in buffers {
            let Some(uri) = b.get("uri").and_then(|u| u.as_str()) else {
                continue;
            };
            if uri.starts_with("data:") {
                continue;
            }
            let uri = percent_encoding::percent_decode_str(uri)
                .decode_utf8_lossy()
                .into_owned();
            let data = std::fs::read(dir.join(&uri))?;
            total += data.len();
            if total > MAX_INLINED {
                return Ok(None);
            }
            b["uri"] = format!(
                "data:application/octet-stream;base64,{}",
                tbn_test_assets::gltf::base64(&data)
            )
            .into();
        }
    }
    Ok(Some(serde_json::to_vec(&doc)?))
}

/// 16 × 16 crops (the `normal_map` target's format: width − 2, then RGBA rows) from the
/// middle of every normal map the asset's folder holds.
fn normal_map_crops(
    asset: &Path,
    stem: &str,
    add: &mut impl FnMut(&str, &str, &[u8]) -> Result<()>,
) -> Result<()> {
    let Some(dir) = asset.parent() else {
        return Ok(());
    };
    for f in listing(dir) {
        let name = f
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .to_lowercase();
        if !name.contains("normal") || !(name.ends_with(".png") || name.ends_with(".jpg")) {
            continue;
        }
        let Ok(img) = image::open(&f) else { continue };
        let img = img.to_rgba8();
        let (w, h) = img.dimensions();
        if w < 16 || h < 16 {
            continue;
        }
        let crop = image::imageops::crop_imm(&img, w / 2 - 8, h / 2 - 8, 16, 16).to_image();
        let mut bytes = vec![14u8];
        bytes.extend(crop.into_raw());
        add("normal_map", &format!("{stem}-{name}"), &bytes)?;
    }
    Ok(())
}
