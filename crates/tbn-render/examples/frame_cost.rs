//! Renders the built-in scene headless, writes the assignment's Figure 2 (without / with
//! normal mapping) to `compare.png` in the temp folder, and measures the frame cost of the
//! normal-mapped pipeline against the plain one on the same scene.
//!
//! ```text
//! cargo run --release -p tbn-render --example frame_cost [-- SIZE FRAMES]
//! ```

use std::time::Instant;

use tbn_render::{Camera, RenderOptions, Renderer, UploadOptions, View};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let size: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(512);
    let frames: u32 = args.next().and_then(|s| s.parse().ok()).unwrap_or(60);
    let mut renderer = Renderer::new_headless()?;
    if let Some(a) = renderer.adapter_info() {
        eprintln!(
            "adapter: {} ({:?}), driver {}",
            a.name, a.backend, a.driver_info
        );
    }
    let gpu = renderer.upload(&tbn_render::default_scene(), &UploadOptions::default())?;
    let camera = Camera::orbit(gpu.bounds, 30f32.to_radians(), 20f32.to_radians(), 2.8);
    let target = renderer.target(size, size);
    let mut cost = |view: View| -> Result<f64, Box<dyn std::error::Error>> {
        let options = RenderOptions {
            view,
            ..Default::default()
        };
        // Warm-up: compiles the pipeline.
        renderer.render(&gpu, &camera, &options, &target);
        renderer.read(&target)?;
        let t = Instant::now();
        for _ in 0..frames {
            renderer.render(&gpu, &camera, &options, &target);
        }
        // Reading back waits for every frame to finish.
        renderer.read(&target)?;
        Ok(t.elapsed().as_secs_f64() * 1e3 / f64::from(frames))
    };
    let plain = cost(View::LitFlat)?;
    let mapped = cost(View::Lit)?;
    eprintln!(
        "{size}x{size}, {frames} frames: plain {plain:.2} ms/frame, normal-mapped {mapped:.2} ms/frame, ratio {:.2}",
        mapped / plain
    );
    let out = std::env::temp_dir().join("compare.png");
    let img = renderer.render_image(
        &gpu,
        &camera,
        &RenderOptions {
            view: View::Compare,
            ..Default::default()
        },
        2 * size,
        size,
    )?;
    img.save(&out)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}
