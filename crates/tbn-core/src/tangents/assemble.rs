//! Assembling a method's result into [`TangentFrames`]: from one frame per vertex (methods
//! that never split), or from one frame per corner, splitting the vertices whose corners
//! disagree; missing, non-finite or zero frames fall back to the basis frame and are
//! counted.

use glam::Vec4;

use super::{Prepared, TangentFrames, TangentMethod, TangentReport, basis};

/// A method's frame as the result keeps it: `T` of unit length (renormalised only where
/// rounding pushed it off, and without underflow where it is tiny: see [`basis::unit`])
/// and `w` exactly ±1. `None` for a non-finite or zero `T`, which falls back.
fn cleaned(f: Vec4) -> Option<Vec4> {
    if !f.is_finite() {
        return None;
    }
    let t = f.truncate();
    let l2 = t.length_squared();
    let t = if (l2 - 1.0).abs() > 1e-6 {
        basis::unit(t)?
    } else {
        t
    };
    Some(Vec4::from((t, if f.w < 0.0 { -1.0 } else { 1.0 })))
}

/// Builds [`TangentFrames`] from one frame per vertex, for methods that never split:
/// the index list is the input's, and missing or non-finite frames fall back.
pub(crate) fn frames_per_vertex(
    method: TangentMethod,
    input: &Prepared<'_>,
    frames: Vec<Option<Vec4>>,
    mut report: TangentReport,
) -> TangentFrames {
    let vertex_count = input.positions.len();
    let mut used = vec![0u32; vertex_count];
    for &v in input.indices {
        used[v as usize] += 1;
    }
    let tangents = frames
        .into_iter()
        .enumerate()
        .map(|(v, f)| {
            if used[v] == 0 {
                report.unreferenced_vertices += 1;
                return basis::frame_from_normal(input.normals[v]);
            }
            match f.and_then(cleaned) {
                Some(f) => f,
                None => {
                    report.fallback_corners += used[v] as usize;
                    basis::frame_from_normal(input.normals[v])
                }
            }
        })
        .collect::<Vec<_>>();
    report.position_scale_exponent = input.position_scale_exponent;
    TangentFrames {
        method,
        tangents,
        source_vertex: (0..vertex_count as u32).collect(),
        indices: input.indices.to_vec(),
        vertex_count,
        split_vertices: 0,
        report,
    }
}

/// A corner's frame as the result keeps it: the method's frame [`cleaned`], or the basis
/// frame of the vertex normal `n` (counted in the report) where there is none.
#[inline]
fn corner_frame(frame: Option<Vec4>, n: glam::Vec3, report: &mut TangentReport) -> Vec4 {
    match frame.and_then(cleaned) {
        Some(f) => f,
        None => {
            report.fallback_corners += 1;
            basis::frame_from_normal(n)
        }
    }
}

/// One frame per corner (`frame_of(c)` for corner `c`), each as [`frames_from`] would
/// write it, without splitting: the per-corner entry points.
pub(crate) fn corners_from(
    input: &Prepared<'_>,
    frame_of: impl Fn(usize) -> Option<Vec4>,
    report: &mut TangentReport,
) -> Vec<Vec4> {
    report.position_scale_exponent = input.position_scale_exponent;
    input
        .indices
        .iter()
        .enumerate()
        .map(|(c, &v)| corner_frame(frame_of(c), input.normals[v as usize], report))
        .collect()
}

/// Builds [`TangentFrames`] from one frame per corner (`frame_of(c)` for corner `c`, `None`
/// where the method has none), splitting vertices whose corners disagree (bitwise) and
/// replacing any missing, non-finite or zero frame by the basis fallback.
pub(crate) fn frames_from(
    method: TangentMethod,
    input: &Prepared<'_>,
    frame_of: impl Fn(usize) -> Option<Vec4>,
    mut report: TangentReport,
) -> TangentFrames {
    let vertex_count = input.positions.len();
    const UNSET: u32 = u32::MAX;
    let mut tangents = vec![Vec4::ZERO; vertex_count];
    let mut assigned = vec![false; vertex_count];
    let mut source_vertex: Vec<u32> = (0..vertex_count as u32).collect();
    // Chain of copies per output vertex, so each original vertex's variants are found fast.
    let mut next_copy = vec![UNSET; vertex_count];
    let mut indices = Vec::with_capacity(input.indices.len());
    let mut split_vertices = 0;
    let same = |a: Vec4, b: Vec4| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits);

    for (c, &v) in input.indices.iter().enumerate() {
        let v = v as usize;
        let frame = corner_frame(frame_of(c), input.normals[v], &mut report);
        if !assigned[v] {
            assigned[v] = true;
            tangents[v] = frame;
            indices.push(v as u32);
            continue;
        }
        if same(tangents[v], frame) {
            indices.push(v as u32);
            continue;
        }
        let mut at = v;
        let out = loop {
            if next_copy[at] == UNSET {
                if at == v {
                    split_vertices += 1;
                }
                let new = tangents.len();
                tangents.push(frame);
                source_vertex.push(v as u32);
                next_copy.push(UNSET);
                next_copy[at] = new as u32;
                break new;
            }
            at = next_copy[at] as usize;
            if same(tangents[at], frame) {
                break at;
            }
        };
        indices.push(out as u32);
    }
    for v in 0..vertex_count {
        if !assigned[v] {
            report.unreferenced_vertices += 1;
            tangents[v] = basis::frame_from_normal(input.normals[v]);
        }
    }
    report.position_scale_exponent = input.position_scale_exponent;
    TangentFrames {
        method,
        tangents,
        source_vertex,
        indices,
        vertex_count,
        split_vertices,
        report,
    }
}
