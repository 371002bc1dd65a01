//! Assembling a method's result into [`TangentFrames`]: from one frame per vertex (methods
//! that never split), or from one frame per corner, splitting the vertices whose corners
//! disagree; missing, non-finite or zero frames fall back to the basis frame and are
//! counted.

use glam::Vec4;

use super::index_hash::IndexMap;
use super::{Prepared, Remap, TangentFrames, TangentMethod, TangentReport, basis};

/// A method's frame as the result keeps it: `T` of unit length (renormalised only where
/// rounding pushed it off, and without underflow where it is tiny: see [`basis::unit`])
/// and `w` exactly ±1. `None` for a non-finite or zero `T`, which falls back.
pub(crate) fn cleaned(f: Vec4) -> Option<Vec4> {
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

/// Builds [`TangentFrames`] from one frame per vertex (`frame(v)`), for methods that
/// never split: the index list is the input's. A vertex without a frame (`None`,
/// non-finite or zero) gets the basis frame of its normal, and its corners are counted as
/// fallbacks, or the vertex as unreferenced when no corner names it. Those are counted in
/// one pass over the index list, made only when some vertex has no frame.
pub(crate) fn frames_per_vertex(
    method: TangentMethod,
    input: &Prepared<'_>,
    frame: impl Fn(usize) -> Option<Vec4>,
    report: TangentReport,
) -> TangentFrames {
    let vertex_count = input.positions.len();
    let mut missing = false;
    let tangents: Vec<Vec4> = (0..vertex_count)
        .map(|v| {
            frame(v).and_then(cleaned).unwrap_or_else(|| {
                missing = true;
                // A NaN marks the vertex for `fill_missing`.
                Vec4::NAN
            })
        })
        .collect();
    from_vertex_frames(method, input, tangents, missing, report)
}

/// [`frames_per_vertex`] from the cleaned frames, NaN where a vertex has none (`missing`
/// says whether any has none).
pub(crate) fn from_vertex_frames(
    method: TangentMethod,
    input: &Prepared<'_>,
    mut tangents: Vec<Vec4>,
    missing: bool,
    mut report: TangentReport,
) -> TangentFrames {
    if missing {
        fill_missing(input, &mut tangents, &mut report);
    }
    finish(method, input, tangents, Splitter::default(), report)
}

/// Gives every original vertex still marked NaN in `tangents` the basis frame of its
/// normal, counting its corners as fallbacks, or the vertex as unreferenced when no corner
/// names it: one pass over the index list, with no table of its own. While it counts, a
/// marked vertex's `y` holds its corner count as integer bits (`x` stays NaN, the mark).
pub(crate) fn fill_missing(
    input: &Prepared<'_>,
    tangents: &mut [Vec4],
    report: &mut TangentReport,
) {
    let tangents = &mut tangents[..input.positions.len()];
    for t in tangents.iter_mut().filter(|t| t.is_nan()) {
        *t = Vec4::new(f32::NAN, f32::from_bits(0), 0.0, 0.0);
    }
    for &v in input.indices {
        let t = &mut tangents[v as usize];
        if t.x.is_nan() {
            t.y = f32::from_bits(t.y.to_bits().saturating_add(1));
        }
    }
    for (v, t) in tangents.iter_mut().enumerate() {
        if t.x.is_nan() {
            match t.y.to_bits() {
                0 => report.unreferenced_vertices += 1,
                u => report.fallback_corners += u as usize,
            }
            *t = basis::frame_from_normal(input.normals[v]);
        }
    }
}

/// What a corner gets where its method has no frame (counted in
/// [`TangentReport::fallback_corners`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fallback {
    /// [`basis::frame_from_normal`] of the vertex normal.
    Basis,
    /// For the MikkTSpace methods, the basis frame's T with the w the C reference writes
    /// where it has no frame for a corner (a degenerate triangle no healthy one shares a
    /// vertex with, a triangle whose UVs span no area): its initial tangent space, T =
    /// (1, 0, 0) with orientation "not preserving", w = −1 (checked against mikktspace-sys
    /// by `tbn-bench`'s `fallback_w_is_the_c_references`). A frame the method made but
    /// `cleaned` refuses (a group whose sum is zero) keeps its own w. T stays the basis
    /// frame's, which is perpendicular to N where (1, 0, 0) need not be.
    MikkTSpace,
}

impl Fallback {
    /// The fallback frame at a vertex of normal `n`, for a corner whose method gave
    /// `unusable` (a frame `cleaned` refuses) or nothing.
    pub(crate) fn frame(self, n: glam::Vec3, unusable: Option<Vec4>) -> Vec4 {
        let f = basis::frame_from_normal(n);
        match self {
            Fallback::Basis => f,
            Fallback::MikkTSpace => {
                // The C reference's initial orientation is false, w = −1 (mikktspace.c,
                // `genTangSpace` zeroes the tangent spaces before computing any).
                let w = match unusable.map(|u| u.w) {
                    Some(w) if w > 0.0 => 1.0,
                    _ => -1.0,
                };
                f.truncate().extend(w)
            }
        }
    }
}

/// A corner's frame as the result keeps it: the method's frame [`cleaned`], or the
/// `fallback` at the vertex normal `n` (counted in the report) where there is none.
#[inline]
pub(crate) fn corner_frame(
    frame: Option<Vec4>,
    n: glam::Vec3,
    fallback: Fallback,
    report: &mut TangentReport,
) -> Vec4 {
    let (f, fell_back) = cleaned_or_fallback(frame, n, fallback);
    report.fallback_corners += usize::from(fell_back);
    f
}

/// [`corner_frame`] without the count: the frame, and whether it is the fallback.
#[inline]
pub(crate) fn cleaned_or_fallback(
    frame: Option<Vec4>,
    n: glam::Vec3,
    fallback: Fallback,
) -> (Vec4, bool) {
    match frame.and_then(cleaned) {
        Some(f) => (f, false),
        None => (fallback.frame(n, frame), true),
    }
}

/// One frame per corner (`frame_of(c)` for corner `c`), each as [`frames_from`] would
/// write it, without splitting: the per-corner entry points.
pub(crate) fn corners_from(
    input: &Prepared<'_>,
    frame_of: impl Fn(usize) -> Option<Vec4>,
    fallback: Fallback,
    report: &mut TangentReport,
) -> Vec<Vec4> {
    report.position_scale_exponent = input.position_scale_exponent;
    input
        .indices
        .iter()
        .enumerate()
        .map(|(c, &v)| corner_frame(frame_of(c), input.normals[v as usize], fallback, report))
        .collect()
}

/// The copies a split makes: each vertex keeps its first corner's frame (in
/// `tangents[v]`, a NaN until a corner names it); a corner whose frame differs from every
/// variant made so far gets a new copy, and only the corners on copies are listed in the
/// remap.
#[derive(Default)]
pub(crate) struct Splitter {
    /// The frame of each copy (appended to the originals' by [`finish`], so the originals'
    /// buffer does not double its capacity for a few copies).
    copies: Vec<Vec4>,
    /// The original vertex of each copy.
    pub copy_of: Vec<u32>,
    /// The corners on copies, ascending when corners are placed in order.
    pub remapped: Vec<Remap>,
    /// How many original vertices have a copy.
    pub split_vertices: usize,
    /// The first copy of each split vertex, and each copy's next (`UNSET` ends the
    /// chain), so a vertex's variants are found without a per-vertex table.
    first_copy: IndexMap<u32>,
    next_copy: Vec<u32>,
}

impl Splitter {
    const UNSET: u32 = u32::MAX;

    /// Places corner `c` of vertex `v` with `frame` (cleaned), `tangents` holding the
    /// original vertices' frames.
    pub fn place(&mut self, tangents: &mut [Vec4], c: usize, v: u32, frame: Vec4) {
        let vertex_count = tangents.len();
        let same =
            |a: Vec4, b: Vec4| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits);
        let own = &mut tangents[v as usize];
        if own.x.is_nan() {
            *own = frame;
            return;
        }
        if same(*own, frame) {
            return;
        }
        let new = (vertex_count + self.copy_of.len()) as u32;
        let out = match self.first_copy.get(&v) {
            None => {
                self.split_vertices += 1;
                self.first_copy.insert(v, new);
                new
            }
            Some(&first) => {
                let mut at = first;
                loop {
                    if same(self.copies[at as usize - vertex_count], frame) {
                        break at;
                    }
                    let k = at as usize - vertex_count;
                    if self.next_copy[k] == Self::UNSET {
                        self.next_copy[k] = new;
                        break new;
                    }
                    at = self.next_copy[k];
                }
            }
        };
        if out == new {
            self.copies.push(frame);
            self.copy_of.push(v);
            self.next_copy.push(Self::UNSET);
        }
        self.remapped.push(Remap {
            corner: c as u32,
            vertex: out,
        });
    }
}

/// Builds [`TangentFrames`] from one frame per corner (`frame_of(c)` for corner `c`, `None`
/// where the method has none), splitting vertices whose corners disagree (bitwise, see
/// [`Splitter`]) and replacing any missing, non-finite or zero frame by `fallback`.
/// Vertices no corner names get the basis frame.
pub(crate) fn frames_from(
    method: TangentMethod,
    input: &Prepared<'_>,
    frame_of: impl Fn(usize) -> Option<Vec4>,
    fallback: Fallback,
    mut report: TangentReport,
) -> TangentFrames {
    let vertex_count = input.positions.len();
    // A NaN marks a vertex no corner has named yet: no cleaned frame is NaN.
    let mut tangents = vec![Vec4::NAN; vertex_count];
    let mut split = Splitter::default();
    for (c, &v) in input.indices.iter().enumerate() {
        let frame = corner_frame(
            frame_of(c),
            input.normals[v as usize],
            fallback,
            &mut report,
        );
        split.place(&mut tangents, c, v, frame);
    }
    for (v, t) in tangents[..vertex_count].iter_mut().enumerate() {
        if t.x.is_nan() {
            report.unreferenced_vertices += 1;
            *t = basis::frame_from_normal(input.normals[v]);
        }
    }
    finish(method, input, tangents, split, report)
}

/// The result, from the frames and the split that made them.
pub(crate) fn finish(
    method: TangentMethod,
    input: &Prepared<'_>,
    mut tangents: Vec<Vec4>,
    split: Splitter,
    mut report: TangentReport,
) -> TangentFrames {
    tangents.reserve_exact(split.copies.len());
    tangents.extend_from_slice(&split.copies);
    report.position_scale_exponent = input.position_scale_exponent;
    TangentFrames {
        method,
        tangents,
        copy_of: split.copy_of,
        remapped: split.remapped,
        corner_count: input.indices.len(),
        vertex_count: input.positions.len(),
        split_vertices: split.split_vertices,
        report,
    }
}
