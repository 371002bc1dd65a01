//! Writes the built-in scene's generated textures (brick normal map and base colour) to a
//! folder, or with `--check` verifies that the files there are what the code generates.
//!
//! ```text
//! cargo run -p tbn-render --example assets -- [--check] DIR
//! ```

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let check = args.iter().any(|a| a == "--check");
    let dir = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
        .ok_or("usage: assets [--check] DIR")?;
    let (normal, base) = tbn_render::default_scene::brick_maps(256);
    let mut stale = Vec::new();
    for (name, img) in [
        ("bricks-normal.png", normal),
        ("bricks-base-color.png", base),
    ] {
        let path = dir.join(name);
        if check {
            let same = image::open(&path)
                .map(|old| old.to_rgba8().as_raw() == img.as_raw())
                .unwrap_or(false);
            if !same {
                stale.push(path.display().to_string());
            }
        } else {
            std::fs::create_dir_all(&dir)?;
            img.save(&path)?;
            eprintln!("wrote {}", path.display());
        }
    }
    if !stale.is_empty() {
        return Err(format!(
            "out of date with the generator: {} (run `cargo xtask assets`)",
            stale.join(", ")
        )
        .into());
    }
    if check {
        eprintln!("assets: generated textures match {}", dir.display());
    }
    Ok(())
}
