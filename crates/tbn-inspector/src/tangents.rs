//! `tbn tangents`: one method's frames, one per original vertex.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use serde::Serialize;
use tbn_core::{Precision, TangentMethod, TangentOptions};

#[derive(Serialize)]
struct Output {
    primitives: Vec<PrimitiveTangents>,
}

#[derive(Serialize)]
struct PrimitiveTangents {
    mesh: usize,
    primitive: usize,
    vertex_count: usize,
    split_vertices: usize,
    tangents: Vec<[f32; 4]>,
}

/// Runs the subcommand; returns the exit code (0, or 1 when any corner fell back).
pub fn run(
    file: &Path,
    method: TangentMethod,
    uv_set: Option<usize>,
    f64: bool,
    json: bool,
    out: &mut impl Write,
) -> anyhow::Result<u8> {
    let scene = tbn_core::loaders::load(file)?;
    let mut primitives = Vec::new();
    let mut fallbacks = 0;
    for (m, p) in scene.primitives() {
        let prim = &p.primitive;
        let uv_set = uv_set.unwrap_or_else(|| {
            scene
                .material_of(prim)
                .and_then(|mat| mat.normal_texture)
                .map_or(0, |n| n.texture.uv_set() as usize)
        });
        let options = TangentOptions {
            method,
            uv_set,
            precision: if f64 { Precision::F64 } else { Precision::F32 },
        };
        let frames = tbn_core::generate(prim, &options)
            .with_context(|| format!("{}: mesh {m} primitive {}", file.display(), p.index))?;
        fallbacks += frames.report.fallback_corners;
        primitives.push(PrimitiveTangents {
            mesh: m,
            primitive: p.index,
            vertex_count: prim.vertex_count(),
            split_vertices: frames.split_vertices,
            tangents: frames
                .per_original_vertex()
                .iter()
                .map(|t| t.to_array())
                .collect(),
        });
    }
    if json {
        serde_json::to_writer(&mut *out, &Output { primitives })?;
        writeln!(out)?;
    } else {
        writeln!(out, "{} — {method}", file.display())?;
        for p in &primitives {
            writeln!(
                out,
                "mesh {} primitive {}: {} vertices, {} split",
                p.mesh, p.primitive, p.vertex_count, p.split_vertices
            )?;
            for (v, t) in p.tangents.iter().enumerate() {
                writeln!(
                    out,
                    "  {v:>6}  {:>10.6} {:>10.6} {:>10.6}  {:+}",
                    t[0], t[1], t[2], t[3]
                )?;
            }
        }
    }
    Ok(u8::from(fallbacks > 0))
}
