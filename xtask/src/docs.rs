//! Pictures for the README that take more than one `tbn render`.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};

/// `docs/fix-before-after.png`: NormalTangentMirrorTest after `gltfpack -gt -noq` (left)
/// and that file after `tbn fix --regenerate` (right), both drawn by `tbn render` head-on.
/// Needs the shared assets and the node tools (`npm ci` in `xtask/node-tools`).
pub fn fix_picture(root: &Path, assets: &Path) -> Result<()> {
    let gltfpack = root.join("xtask/node-tools/node_modules/.bin/gltfpack");
    if !gltfpack.exists() {
        bail!(
            "{} is missing: run npm ci in xtask/node-tools",
            gltfpack.display()
        );
    }
    let work = root.join("target/fix-picture");
    std::fs::create_dir_all(&work)?;
    let input = assets.join("NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    let packed = work.join("gltfpack.glb");
    let fixed = work.join("fixed.glb");
    run(Command::new(&gltfpack)
        .arg("-i")
        .arg(&input)
        .arg("-o")
        .arg(&packed)
        .args(["-gt", "-noq"]))?;
    let tbn = |args: &[&str]| -> Result<()> {
        run(
            Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
                .args(["run", "--locked", "-q", "-p", "tbn-inspector", "--"])
                .args(args)
                .current_dir(root),
        )
    };
    let s = |p: &Path| p.to_string_lossy().into_owned();
    tbn(&[
        "fix",
        &s(&packed),
        "--out",
        &s(&fixed),
        "--regenerate",
        "--force",
    ])?;
    let mut halves = Vec::new();
    for (file, png) in [
        (&packed, work.join("before.png")),
        (&fixed, work.join("after.png")),
    ] {
        tbn(&[
            "render",
            &s(file),
            "--out",
            &s(&png),
            "--camera",
            "front-ortho",
            "--size",
            "480x480",
            "--force",
        ])?;
        halves.push(
            image::open(&png)
                .with_context(|| format!("reading {}", png.display()))?
                .to_rgb8(),
        );
    }
    let (w, h) = halves[0].dimensions();
    let mut out = image::RgbImage::from_pixel(2 * w + 8, h, image::Rgb([255, 255, 255]));
    image::imageops::replace(&mut out, &halves[0], 0, 0);
    image::imageops::replace(&mut out, &halves[1], i64::from(w) + 8, 0);
    let target = root.join("docs/fix-before-after.png");
    out.save(&target)
        .with_context(|| format!("writing {}", target.display()))?;
    eprintln!("xtask: wrote {}", target.display());
    Ok(())
}

fn run(c: &mut Command) -> Result<()> {
    let status = c.status().with_context(|| format!("running {c:?}"))?;
    if !status.success() {
        bail!("{c:?} failed ({status})");
    }
    Ok(())
}
