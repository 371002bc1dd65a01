//! The peers measured beside our methods, fed the same data: meshoptimizer 1.3's
//! `generate_tangents` (the `meshopt` crate) in its MikkTSpace-compatible and its own
//! mode, and the C MikkTSpace (`mikktspace-sys`, mmikk/MikkTSpace's `genTangSpaceDefault`).
//!
//! Every peer returns one frame per corner (glTF's convention: bitangent =
//! cross(N, T.xyz)·w), which the metrics compare corner by corner.

use std::sync::atomic::{AtomicBool, Ordering};

use glam::Vec4;
use tbn_core::Primitive;

/// A generator that is not ours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Peer {
    /// meshoptimizer 1.3, `TangentOptions::Compatible`: MikkTSpace's weighting and
    /// fallbacks.
    MeshoptCompatible,
    /// meshoptimizer 1.3, `TangentOptions::None`: its own weighting (not MikkTSpace).
    Meshopt,
    /// The C reference, mmikk/MikkTSpace `genTangSpaceDefault`, through `mikktspace-sys`.
    MikkTSpaceC,
}

impl Peer {
    /// Every peer, in the order the tables list them.
    pub const ALL: [Peer; 3] = [Peer::MikkTSpaceC, Peer::MeshoptCompatible, Peer::Meshopt];

    /// The name in the JSON and the tables.
    pub fn name(self) -> &'static str {
        match self {
            Peer::MeshoptCompatible => "meshopt-compatible",
            Peer::Meshopt => "meshopt",
            Peer::MikkTSpaceC => "mikktspace-c",
        }
    }

    /// Runs the peer on `p`'s UV set 0: one frame per corner.
    pub fn generate(self, p: &Primitive) -> Vec<Vec4> {
        match self {
            Peer::MeshoptCompatible => meshopt_tangents(p, meshopt::TangentOptions::Compatible),
            Peer::Meshopt => meshopt_tangents(p, meshopt::TangentOptions::None),
            Peer::MikkTSpaceC => c_reference(p),
        }
    }
}

/// UV set 0 of `p` in the v-up convention every MikkTSpace implementation expects: for
/// glTF (top-left origin) that is (u, 1 − v), which is what Blender feeds MikkTSpace.
fn v_up_uvs(p: &Primitive) -> Vec<[f32; 2]> {
    let uvs = p.uvs(0).unwrap_or(&[]);
    uvs.iter()
        .map(|&uv| p.uv_convention.to_v_up(uv).to_array())
        .collect()
}

fn meshopt_tangents(p: &Primitive, options: meshopt::TangentOptions) -> Vec<Vec4> {
    route_meshopt_allocations();
    // glam's Vec3 is three f32 (its bytemuck Pod impl), the layout meshoptimizer reads.
    let positions: &[[f32; 3]] = bytemuck::cast_slice(&p.positions);
    let normals: &[[f32; 3]] = bytemuck::cast_slice(&p.normals);
    let uvs = v_up_uvs(p);
    let corners = meshopt::generate_tangents(Some(&p.indices), positions, normals, &uvs, options);
    corners.into_iter().map(Vec4::from).collect()
}

// --- meshoptimizer's allocations, counted by the bench's allocator -------------------

#[allow(unsafe_code)]
unsafe extern "C" {
    fn meshopt_setAllocator(
        allocate: unsafe extern "C" fn(usize) -> *mut std::ffi::c_void,
        deallocate: unsafe extern "C" fn(*mut std::ffi::c_void),
    );
}

/// Bytes in front of each block, holding its size (meshoptimizer's deallocate gets only
/// the pointer); 16 keeps the block 16-aligned like malloc's.
const HEADER: usize = 16;

#[allow(unsafe_code)]
unsafe extern "C" fn meshopt_allocate(size: usize) -> *mut std::ffi::c_void {
    let Ok(layout) = std::alloc::Layout::from_size_align(size + HEADER, HEADER) else {
        return std::ptr::null_mut();
    };
    // SAFETY: the layout has a non-zero size; the header is written inside the block.
    unsafe {
        let base = std::alloc::alloc(layout);
        if base.is_null() {
            return base.cast();
        }
        base.cast::<usize>().write(size);
        base.add(HEADER).cast()
    }
}

#[allow(unsafe_code)]
unsafe extern "C" fn meshopt_deallocate(p: *mut std::ffi::c_void) {
    if p.is_null() {
        return;
    }
    // SAFETY: `p` came from `meshopt_allocate`, so the header sits HEADER bytes before it
    // and holds the size the layout was made from.
    unsafe {
        let base = p.cast::<u8>().sub(HEADER);
        let size = base.cast::<usize>().read();
        let layout = std::alloc::Layout::from_size_align_unchecked(size + HEADER, HEADER);
        std::alloc::dealloc(base, layout);
    }
}

/// Sends meshoptimizer's temporary allocations through Rust's global allocator, so that
/// the bench's counting allocator sees them as it sees ours (once per process).
fn route_meshopt_allocations() {
    static DONE: AtomicBool = AtomicBool::new(false);
    if !DONE.swap(true, Ordering::SeqCst) {
        // SAFETY: both functions have the signatures meshoptimizer expects and are valid
        // for the whole process; no meshoptimizer call is in flight on first use.
        #[allow(unsafe_code)]
        unsafe {
            meshopt_setAllocator(meshopt_allocate, meshopt_deallocate);
        }
    }
}

// --- the C reference -----------------------------------------------------------------

struct CGeometry<'a> {
    p: &'a Primitive,
    uvs: Vec<[f32; 2]>,
    corners: Vec<Vec4>,
}

impl CGeometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.p.indices[3 * face + vert] as usize
    }
}

impl mikktspace_sys::MikkTSpaceInterface for CGeometry<'_> {
    fn get_num_faces(&self) -> usize {
        self.p.indices.len() / 3
    }

    fn get_num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn get_position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.p.positions[self.vertex(face, vert)].to_array()
    }

    fn get_normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.p.normals[self.vertex(face, vert)].to_array()
    }

    fn get_tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.uvs[self.vertex(face, vert)]
    }

    fn set_tspace_basic(&mut self, tangent: [f32; 3], sign: f32, face: usize, vert: usize) {
        // The reference's sign is glTF's w: bitangent = sign · cross(N, T).
        self.corners[3 * face + vert] = Vec4::from((glam::Vec3::from(tangent), sign));
    }
}

/// The C reference on every corner (zero where it writes nothing).
fn c_reference(p: &Primitive) -> Vec<Vec4> {
    let mut g = CGeometry {
        p,
        uvs: v_up_uvs(p),
        corners: vec![Vec4::ZERO; p.indices.len()],
    };
    if !mikktspace_sys::gen_tang_space_default(&mut g) {
        g.corners.fill(Vec4::ZERO);
    }
    g.corners
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generator::{Generator, Output, Variant, generate};
    use crate::meshes;
    use tbn_core::{Precision, TangentMethod};

    fn run(mesh: &meshes::BenchMesh, generator: Generator) -> Output {
        let v = Variant {
            generator,
            precision: Precision::F32,
            threads: 1,
        };
        generate(mesh, v).expect("generates")
    }

    /// The peer adapters feed the same UV convention and read the same w sign as ours:
    /// the C reference equals bevy_mikktspace (its Rust port) bit for bit, and
    /// meshoptimizer's compatible mode is MikkTSpace up to its cheaper acos, on a
    /// mirrored torus (both handednesses); and the same torus stored with glTF's top-left
    /// UV origin gives the peers the same frames.
    #[test]
    fn peers_agree_with_the_reference_conventions() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let mesh = meshes::torus(20_000, true);
        let c = run(&mesh, Generator::Peer(Peer::MikkTSpaceC));
        let idx = &mesh.primitive.indices;
        let bevy = run(&mesh, Generator::Ours(TangentMethod::MikkTSpaceReference));
        assert_eq!(c.len(), mesh.primitive.indices.len());
        assert!(c.bitwise_eq(&Output::Corners(
            (0..bevy.len()).map(|k| bevy.corner(idx, k)).collect()
        )));
        let negative = (0..c.len()).filter(|&k| c.corner(idx, k).w < 0.0).count();
        assert!(
            negative > 0 && negative < c.len(),
            "both handednesses: {negative}"
        );
        let ours = run(&mesh, Generator::Ours(TangentMethod::MikkTSpace));
        for (generator, max_deg) in [
            (Generator::Peer(Peer::MeshoptCompatible), 0.05),
            (Generator::Peer(Peer::Meshopt), 1.0),
            (Generator::Ours(TangentMethod::MikkTSpace), 1e-3),
        ] {
            let out = if generator == Generator::Ours(TangentMethod::MikkTSpace) {
                &ours
            } else {
                &run(&mesh, generator)
            };
            let vs = crate::metrics::vs_reference(out, &c, idx);
            assert_eq!(vs.w_mismatch_fraction, 0.0, "{}", generator.name());
            assert!(vs.angle_deg_max < max_deg, "{}: {vs:?}", generator.name());
        }
        // glTF's origin is top-left: (u, 1 − v) of the same surface is the same tangent.
        let mut flipped = meshes::torus(20_000, true);
        assert_eq!(
            flipped.primitive.uv_convention,
            tbn_core::UvConvention::BottomLeft
        );
        flipped.primitive.uv_convention = tbn_core::UvConvention::TopLeft;
        for uv in &mut flipped.primitive.uv_sets[0] {
            uv.y = 1.0 - uv.y;
        }
        for peer in Peer::ALL {
            let a = run(&mesh, Generator::Peer(peer));
            let b = run(&flipped, Generator::Peer(peer));
            let vs = crate::metrics::vs_reference(&b, &a, idx);
            assert_eq!(vs.w_mismatch_fraction, 0.0, "{}", peer.name());
            assert!(vs.angle_deg_max < 1e-2, "{}: {vs:?}", peer.name());
        }
    }

    /// meshoptimizer's allocations reach the counting allocator (its temporary arrays are
    /// several times the output), so its peak is comparable with ours.
    #[test]
    fn meshopt_allocations_are_counted() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let mesh = meshes::torus(20_000, false);
        let (out, peak) =
            crate::alloc::peak_extra(|| Peer::MeshoptCompatible.generate(&mesh.primitive));
        let output_bytes = out.len() * 16;
        assert!(
            peak > output_bytes + output_bytes / 2,
            "peak {peak}, output {output_bytes}"
        );
    }

    /// Where MikkTSpace has no frame for a corner, ours gives the w the C reference writes
    /// there (−1, its initial orientation): a triangle without UV area, a mesh of
    /// degenerate triangles, and the UV sphere's pole triangle at the u seam, whose corner
    /// on the seam's pole vertex no healthy triangle shares. The frames are also the C
    /// reference's there, up to the sign of zero, where its (1, 0, 0) is perpendicular to N.
    #[test]
    fn fallback_w_is_the_c_references() {
        let _serial = crate::alloc::testing::one_at_a_time();
        use glam::{Vec2, Vec3};
        use tbn_core::Primitive;
        let prim = |positions: Vec<Vec3>, n: Vec3, uvs: Vec<Vec2>, indices: Vec<u32>| Primitive {
            normals: vec![n; positions.len()],
            positions,
            uv_sets: vec![uvs],
            indices,
            ..Primitive::empty(tbn_core::UvConvention::BottomLeft)
        };
        let (nu, nv) = tbn_core::analytic::segments_for(10_000);
        let cases = [
            (
                "zero UV area",
                prim(
                    vec![Vec3::ZERO, Vec3::X, Vec3::Y],
                    Vec3::Z,
                    vec![Vec2::splat(0.5); 3],
                    vec![0, 1, 2],
                ),
            ),
            (
                "all degenerate",
                prim(
                    vec![Vec3::ZERO, Vec3::ZERO, Vec3::X, Vec3::X],
                    Vec3::Y,
                    vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE],
                    vec![0, 1, 2, 0, 2, 3, 1, 1, 1],
                ),
            ),
            ("sphere", tbn_core::analytic::sphere(nu, nv, 1.0).primitive),
        ];
        for (what, p) in &cases {
            let c = Peer::MikkTSpaceC.generate(p);
            let options = tbn_core::TangentOptions::new(TangentMethod::MikkTSpace);
            let ours = tbn_core::generate(p, &options).expect("generates");
            assert!(
                ours.report.fallback_corners > 0,
                "{what}: no fallback to test"
            );
            for (k, r) in c.iter().enumerate() {
                let t = ours.corner(&p.indices, k);
                assert_eq!(t.w, r.w, "{what}: corner {k}: ours {t}, C {r}");
                let angle = tbn_core::diagnostics::angle_deg(t.truncate(), r.truncate());
                assert!(angle < 1e-3, "{what}: corner {k}: ours {t}, C {r}");
            }
        }
    }
}
