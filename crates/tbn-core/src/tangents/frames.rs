//! [`TangentFrames`], the result of every tangent method: a frame per output vertex and a
//! sparse remap of the corners that use a copy of their vertex.

use glam::Vec4;

use super::{TangentMethod, TangentReport};
use crate::error::MeshError;
use crate::mesh::MeshView;

/// A corner that uses a copy of its vertex instead of the vertex itself: see
/// [`TangentFrames::remapped`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Remap {
    /// The corner: its position in the input's index list.
    pub corner: u32,
    /// The output vertex it uses, a copy (`>= vertex_count`).
    pub vertex: u32,
}

/// The result of every tangent method.
///
/// The index list over the output vertices is the input's, except at the corners listed
/// in [`TangentFrames::remapped`]: a sparse remap, so a method that splits no vertex
/// (seed, lengyel on a mesh without mirrored UVs, MikkTSpace where no corners of a vertex
/// disagree) returns no index list at all. [`TangentFrames::indices`] builds the whole
/// list for a renderer that needs it.
#[derive(Clone, Debug, PartialEq)]
pub struct TangentFrames {
    /// The method that produced the frames.
    pub method: TangentMethod,
    /// One frame per output vertex, glTF convention. The first `vertex_count` entries
    /// belong to the original vertices (each gets its first corner's frame); the rest are
    /// copies made where a vertex's corners disagree.
    pub tangents: Vec<Vec4>,
    /// For every copy, the original vertex it copies: output vertex `vertex_count + k`
    /// copies `copy_of[k]`. Empty when no vertex was split.
    pub copy_of: Vec<u32>,
    /// The corners whose output vertex is a copy, ascending by corner. Every other corner
    /// `c` uses the input's own `indices[c]`.
    pub remapped: Vec<Remap>,
    /// Number of corners: the length of the input's index list.
    pub corner_count: usize,
    /// Number of original vertices.
    pub vertex_count: usize,
    /// How many original vertices needed at least one copy.
    pub split_vertices: usize,
    /// What the method had to work around.
    pub report: TangentReport,
}

/// How far `|T.xyz|` may be from 1 in [`TangentFrames::check_guarantees`] (f32 rounding
/// of a normalisation).
pub const UNIT_TOLERANCE: f32 = 1e-5;

impl TangentFrames {
    /// Checks the guarantees the module documents for frames made from `input`: as many
    /// corners as the input, every corner referring to a copy of its own vertex, the
    /// remap ascending, every frame finite with `|T.xyz| = 1` (within [`UNIT_TOLERANCE`])
    /// and `w ∈ {−1, +1}`. Returns the first violation, named. The fuzzers and the
    /// property tests use it.
    pub fn check_guarantees(&self, input: &MeshView<'_>) -> Result<(), String> {
        if self.corner_count != input.indices.len() {
            return Err(format!(
                "{} corners out for {} in",
                self.corner_count,
                input.indices.len()
            ));
        }
        if self.vertex_count + self.copy_of.len() != self.tangents.len() {
            return Err("copy_of and tangents differ in length".into());
        }
        let mut last = None;
        for r in &self.remapped {
            if last.is_some_and(|l| l >= r.corner) {
                return Err(format!("remap of corner {} out of order", r.corner));
            }
            last = Some(r.corner);
        }
        for (c, &inp) in input.indices.iter().enumerate() {
            let out = self.corner_vertex(input.indices, c);
            if (out as usize) >= self.tangents.len() || self.source_vertex(out as usize) != inp {
                return Err(format!(
                    "corner {c} refers to output vertex {out}, not a copy of {inp}"
                ));
            }
        }
        for (v, t) in self.tangents.iter().enumerate() {
            if !t.is_finite() {
                return Err(format!("vertex {v}: non-finite frame {t}"));
            }
            if t.w != 1.0 && t.w != -1.0 {
                return Err(format!("vertex {v}: w = {} is not ±1", t.w));
            }
            let len = t.truncate().length();
            if (len - 1.0).abs() > UNIT_TOLERANCE {
                return Err(format!("vertex {v}: |T.xyz| = {len}"));
            }
        }
        Ok(())
    }

    /// One frame per original vertex: its first corner's frame.
    #[must_use]
    pub fn per_original_vertex(&self) -> &[Vec4] {
        &self.tangents[..self.vertex_count]
    }

    /// The original vertex that output vertex `v` copies (`v` itself for an original).
    ///
    /// # Panics
    /// When `v` is not an output vertex (`v >= tangents.len()`).
    #[must_use]
    pub fn source_vertex(&self, v: usize) -> u32 {
        if v < self.vertex_count {
            v as u32
        } else {
            self.copy_of[v - self.vertex_count]
        }
    }

    /// The original vertex of every output vertex, in output order.
    pub fn source_vertices(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.vertex_count as u32).chain(self.copy_of.iter().copied())
    }

    /// The output vertex of corner `c`, where `indices` is the input's index list (the one
    /// the frames were made from).
    ///
    /// # Panics
    /// When `c` is not a corner of `indices`.
    #[must_use]
    pub fn corner_vertex(&self, indices: &[u32], c: usize) -> u32 {
        match self
            .remapped
            .binary_search_by_key(&(c as u32), |r| r.corner)
        {
            Ok(k) => self.remapped[k].vertex,
            Err(_) => indices[c],
        }
    }

    /// The frame of corner `c` (position `c` in `indices`, the input's index list).
    ///
    /// # Panics
    /// When `c` is not a corner of `indices`.
    #[must_use]
    pub fn corner(&self, indices: &[u32], c: usize) -> Vec4 {
        self.tangents[self.corner_vertex(indices, c) as usize]
    }

    /// The triangle list over the output vertices: `input` (the index list the frames were
    /// made from) with the remapped corners replaced.
    ///
    /// # Errors
    /// [`MeshError::AttributeCount`] when `input` has not [`TangentFrames::corner_count`]
    /// indices.
    pub fn indices(&self, input: &[u32]) -> Result<Vec<u32>, MeshError> {
        if input.len() != self.corner_count {
            return Err(MeshError::AttributeCount {
                attribute: "index list".into(),
                count: input.len(),
                expected: self.corner_count,
            });
        }
        let mut out = input.to_vec();
        for r in &self.remapped {
            out[r.corner as usize] = r.vertex;
        }
        Ok(out)
    }

    /// Number of vertex copies added.
    #[must_use]
    pub fn copies(&self) -> usize {
        self.copy_of.len()
    }

    /// `attribute` (one value per original vertex: a position, a UV, a colour) for every
    /// output vertex, so that it can be drawn with [`TangentFrames::indices`].
    ///
    /// # Errors
    /// [`MeshError::AttributeCount`] when `attribute` has not `vertex_count` values.
    pub fn expand<T: Copy>(&self, attribute: &[T]) -> Result<Vec<T>, MeshError> {
        if attribute.len() != self.vertex_count {
            return Err(MeshError::AttributeCount {
                attribute: "expanded attribute".into(),
                count: attribute.len(),
                expected: self.vertex_count,
            });
        }
        let mut out = attribute.to_vec();
        out.extend(self.copy_of.iter().map(|&v| attribute[v as usize]));
        Ok(out)
    }
}
