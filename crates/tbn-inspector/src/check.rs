//! `tbn check`: diagnostics and policy decisions for each file.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;
use tbn_core::diagnostics::{self, PrimitiveDiagnostics, Severity};
use tbn_core::seams::scene::{SceneSeamOptions, examine_scene, finding};
use tbn_core::tangent_stage::Generate;
use tbn_core::{Scene, Skipped, SourceFormat};

#[derive(Serialize)]
struct Output {
    files: Vec<FileReport>,
}

#[derive(Serialize)]
struct FileReport {
    file: PathBuf,
    #[serde(skip_serializing_if = "Option::is_none")]
    format: Option<SourceFormat>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    meshes: usize,
    materials: usize,
    images: usize,
    instances: usize,
    primitives: Vec<PrimitiveDiagnostics>,
    skipped: Vec<Skipped>,
    findings: usize,
}

fn report(file: &Path) -> FileReport {
    let mut r = FileReport {
        file: file.to_owned(),
        format: None,
        error: None,
        meshes: 0,
        materials: 0,
        images: 0,
        instances: 0,
        primitives: Vec::new(),
        skipped: Vec::new(),
        findings: 0,
    };
    match tbn_core::loaders::load(file) {
        Ok(scene) => fill(&mut r, &scene),
        Err(e) => r.error = Some(e.to_string()),
    }
    r
}

fn fill(r: &mut FileReport, scene: &Scene) {
    r.format = Some(scene.format);
    r.meshes = scene.meshes.len();
    r.materials = scene.materials.len();
    r.images = scene.images.len();
    r.instances = scene.instances.len();
    r.primitives = diagnostics::examine_scene(scene);
    // One finding per primitive whose seams visibly break the shading (`tbn seams` ranks
    // them), with the tangents the renderer would use.
    let seams = examine_scene(scene, &SceneSeamOptions::default(), &Generate);
    for s in seams {
        let Ok(report) = &s.report else { continue };
        let Some(f) = finding(report) else { continue };
        if let Some(p) = r
            .primitives
            .iter_mut()
            .find(|p| p.mesh == s.mesh && p.primitive == s.primitive)
        {
            p.findings.push(f);
        }
    }
    r.skipped = scene.skipped.clone();
    r.findings = r.primitives.iter().map(|p| p.findings.len()).sum();
}

/// Runs the subcommand; returns the exit code.
///
/// Folders are searched recursively for `.gltf`, `.glb` and `.obj` files, which are
/// checked in parallel and reported in path order.
pub fn run(files: &[PathBuf], json: bool, out: &mut impl Write) -> anyhow::Result<u8> {
    use rayon::prelude::*;
    let files = crate::walk::expand(files)?;
    let reports: Vec<FileReport> = files.par_iter().map(|f| report(f)).collect();
    let code = if reports.iter().any(|r| r.error.is_some()) {
        2
    } else {
        u8::from(reports.iter().any(|r| r.findings > 0))
    };
    if json {
        serde_json::to_writer_pretty(&mut *out, &Output { files: reports })?;
        writeln!(out)?;
    } else {
        for r in &reports {
            print_text(r, out)?;
        }
    }
    Ok(code)
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        return format!("1 {word}");
    }
    match word {
        "vertex" => format!("{n} vertices"),
        "mesh" => format!("{n} meshes"),
        _ => format!("{n} {word}s"),
    }
}

fn print_text(r: &FileReport, out: &mut impl Write) -> std::io::Result<()> {
    let file = r.file.display();
    if let Some(e) = &r.error {
        return writeln!(out, "{file}: error: {e}");
    }
    writeln!(
        out,
        "{file}: {}, {}, {}",
        plural(r.meshes, "mesh"),
        plural(r.primitives.len(), "primitive"),
        plural(r.materials, "material")
    )?;
    for p in &r.primitives {
        print_primitive(p, out)?;
        for f in &p.findings {
            print_finding(f, out)?;
        }
    }
    for s in &r.skipped {
        writeln!(out, "  skipped {}: {}", s.part, s.reason)?;
    }
    writeln!(
        out,
        "  {}",
        if r.findings == 0 {
            "no findings".to_owned()
        } else {
            plural(r.findings, "finding")
        }
    )
}

/// A primitive's summary lines: counts, the tangent decision, the UV layout, the geometry
/// and the stored-tangent lint.
fn print_primitive(p: &PrimitiveDiagnostics, out: &mut impl Write) -> std::io::Result<()> {
    let name = p
        .name
        .as_deref()
        .map(|n| format!(" '{n}'"))
        .unwrap_or_default();
    writeln!(
        out,
        "  mesh {}{name} primitive {}: {}, {}, {}{}{}",
        p.mesh,
        p.primitive,
        plural(p.vertex_count, "vertex"),
        plural(p.triangle_count, "triangle"),
        plural(p.uv_sets, "UV set"),
        if p.normal_texture {
            ", normal texture"
        } else {
            ""
        },
        if p.normals_reconstructed {
            ", normals reconstructed"
        } else {
            ""
        },
    )?;
    let action = match &p.decision {
        tbn_core::policy::Decision::KeepStored { .. } => "keep stored".to_owned(),
        tbn_core::policy::Decision::Generate { method, uv_set, .. } => {
            format!("generate {method} from TEXCOORD_{uv_set}")
        }
        tbn_core::policy::Decision::NotNeeded { .. } => "none needed".to_owned(),
        tbn_core::policy::Decision::Impossible { .. } => "impossible".to_owned(),
    };
    writeln!(out, "    tangents: {action} ({})", p.decision.reason())?;
    if p.uv_sets > 0 {
        writeln!(
            out,
            "    TEXCOORD_{}: {} seam edges, {} islands ({} mirrored, {} mirror edges), {} flipped triangles; {} split vertices",
            p.uv_set,
            p.uv_seam_edges,
            p.islands.count,
            p.islands.mirrored,
            p.islands.mirror_edges,
            p.islands.flipped_triangles,
            p.split_vertices
        )?;
    }
    writeln!(
        out,
        "    geometry: {} boundary edges, {} non-manifold edges, {} degenerate and {} zero-UV-area triangles",
        p.boundary_edges, p.non_manifold_edges, p.degenerate_triangles, p.zero_uv_area_triangles
    )?;
    if let Some(s) = &p.stored_tangents {
        write!(
            out,
            "    stored tangents: {} with w = -1, max |T·N| {:.4}, {} mixed-w triangles",
            s.negative_w, s.max_abs_dot_normal, s.mixed_w_triangles
        )?;
        if let Some(m) = &s.vs_mikktspace {
            write!(
                out,
                "; vs MikkTSpace: w agrees on {:.2} %, angle median {:.4}° p99 {:.4}° max {:.4}°",
                100.0 * (m.corners - m.w_mismatches) as f64 / m.corners.max(1) as f64,
                m.median_deg,
                m.p99_deg,
                m.max_deg
            )?;
        }
        writeln!(out)?;
    }
    Ok(())
}

/// One finding: its level, code, message and the elements it names.
fn print_finding(f: &diagnostics::Finding, out: &mut impl Write) -> std::io::Result<()> {
    let level = match f.severity {
        Severity::Warning => "warning",
        Severity::Error => "error",
    };
    let listed = f.elements.indices();
    let elements = if listed.is_empty() {
        String::new()
    } else {
        let more = if listed.len() == diagnostics::MAX_LISTED {
            ", …"
        } else {
            ""
        };
        let list: Vec<String> = listed.iter().map(u32::to_string).collect();
        format!(" [{}{more}]", list.join(", "))
    };
    writeln!(out, "    {level}[{}]: {}{elements}", f.code, f.message)
}
