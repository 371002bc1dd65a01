//! `MikkTSpaceReference`: [`bevy_mikktspace`] 1.0, which is byte-exact with the C
//! reference (mmikk/MikkTSpace, `genTangSpaceDefault`) on x86, for users who need the
//! exact bits and as the oracle of our tests.
//!
//! Positions are passed unscaled and UVs in the v-up convention (for glTF that is
//! (u, 1 − v), which is what Blender feeds it). Corners for which the reference produces
//! no frame (a degenerate triangle with no healthy neighbour, a group-with-any triangle
//! no group reached) fall back to the T of [`super::basis::frame_from_normal`] with
//! w = −1, the orientation the C reference writes there, and are counted.
//! The reference's per-triangle bookkeeping is not exposed, so the report lists only
//! degenerate and non-finite triangles found by our own tests of the input.

use glam::Vec4;

use super::{Prepared, TangentFrames, TangentMethod, TangentReport};

struct Geometry<'a, 'b> {
    input: &'a Prepared<'b>,
    corners: Vec<Option<Vec4>>,
}

impl Geometry<'_, '_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.input.indices[3 * face + vert] as usize
    }
}

impl bevy_mikktspace::Geometry for Geometry<'_, '_> {
    fn num_faces(&self) -> usize {
        self.input.indices.len() / 3
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.input.positions[self.vertex(face, vert)].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.input.normals[self.vertex(face, vert)].to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.input.uvs[self.vertex(face, vert)].to_array()
    }

    fn set_tangent(
        &mut self,
        tangent_space: Option<bevy_mikktspace::TangentSpace>,
        face: usize,
        vert: usize,
    ) {
        self.corners[3 * face + vert] = tangent_space.map(|t| Vec4::from(t.tangent_encoded()));
    }
}

pub(crate) fn generate(input: &Prepared<'_>) -> TangentFrames {
    let mut report = TangentReport::default();
    for f in 0..input.indices.len() / 3 {
        if !input.triangle_is_finite(f) {
            report.non_finite_triangles.push(f as u32);
            continue;
        }
        let p = [0, 1, 2].map(|k| input.positions[input.indices[3 * f + k] as usize]);
        if p[0] == p[1] || p[1] == p[2] || p[2] == p[0] {
            report.degenerate_triangles.push(f as u32);
        }
    }
    let mut geometry = Geometry {
        input,
        corners: vec![None; input.indices.len()],
    };
    // The error type has no variants yet; should one appear, every corner falls back.
    if bevy_mikktspace::generate_tangents(&mut geometry).is_err() {
        geometry.corners.fill(None);
    }
    // Corners of non-finite triangles are not trusted, whatever the reference wrote.
    for &f in &report.non_finite_triangles {
        for k in 0..3 {
            geometry.corners[3 * f as usize + k] = None;
        }
    }
    let corners = geometry.corners;
    super::frames_from(
        TangentMethod::MikkTSpaceReference,
        input,
        |c| corners[c],
        super::assemble::Fallback::MikkTSpace,
        report,
    )
}
