//! The bodies of tbn's fuzz targets, one function per target, shared by the libFuzzer
//! binaries (`fuzz_targets/`, run by `cargo xtask fuzz`) and the regression tests that
//! replay every input kept in `regressions/<target>/` on stable.
//!
//! Each function panics exactly when a documented guarantee is broken: the loaders return
//! a scene whose primitives validate or an error (whose message can be formatted), never a
//! panic; every tangent method's frames pass [`TangentFrames::check_guarantees`]; `tbn
//! fix`'s writer turns a file that loads into one that loads with the same meshes, and
//! fixing that again changes nothing.

use std::path::Path;

use arbitrary::{Arbitrary, Unstructured};
use glam::{Vec2, Vec3};
use tbn_core::{
    ImageSource, Primitive, Scene, TangentFrames, TangentMethod, TangentOptions, UvConvention,
};

/// The fuzz targets, by name (each a function of this crate and a bin of `fuzz_targets/`).
pub const TARGETS: [&str; 5] = ["gltf", "obj", "normal_map", "tangents", "fix"];

/// Images larger than this are not decoded by the loader targets (decoding is fuzzed, but
/// a large valid image only costs time).
const MAX_DECODED_INPUT: usize = 1 << 16;

/// glTF JSON or GLB bytes through the lenient loader, then what a scene promises.
pub fn gltf(data: &[u8]) {
    let loaded = tbn_core::loaders::gltf::load_slice(data, None, Path::new("fuzz.gltf"));
    check_loaded(loaded);
}

/// OBJ text, then after the first NUL byte (if any) the text of every `.mtl` it names.
pub fn obj(data: &[u8]) {
    let (text, mtl) = match data.iter().position(|&b| b == 0) {
        Some(at) => (&data[..at], Some(&data[at + 1..])),
        None => (data, None),
    };
    let read = |_: &Path| match mtl {
        Some(m) => Ok(m.to_vec()),
        None => Err(std::io::Error::from(std::io::ErrorKind::NotFound)),
    };
    let loaded =
        tbn_core::loaders::obj::load_slice(text, Path::new(""), Path::new("fuzz.obj"), &read);
    check_loaded(loaded);
}

/// An RGBA8 image: the first byte picks the width (2 to 33), the rest are its rows.
pub fn normal_map(data: &[u8]) {
    let Some((&w, rgba)) = data.split_first() else {
        return;
    };
    let width = 2 + usize::from(w % 32);
    let height = rgba.len() / (4 * width);
    let rgba = &rgba[..width * height * 4];
    let hints = tbn_core::normal_map_convention::examine(width, height, rgba);
    if height < 2 {
        assert!(hints.is_none(), "{width}x{height} examined");
        return;
    }
    let Some(h) = hints else {
        panic!("a valid {width}x{height} image was not examined");
    };
    for (name, v) in [("mean_length", h.mean_length), ("negative_z", h.negative_z)] {
        assert!(v.is_finite(), "{name} = {v}");
    }
    // A buffer of the wrong size is refused, not read past its end.
    assert!(tbn_core::normal_map_convention::examine(width, height + 1, rgba).is_none());
}

/// A mesh as `arbitrary` makes it: any floats (NaN and huge ones included) and indices.
#[derive(Arbitrary, Debug)]
struct FuzzMesh {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    indices: Vec<u32>,
    /// Keep the indices as they came (most then fail validation) rather than wrapped
    /// into range.
    raw_indices: bool,
    top_left: bool,
}

impl FuzzMesh {
    fn primitive(self) -> Primitive {
        let n = self.positions.len();
        let cycle = |v: &[[f32; 3]], i: usize| {
            v.get(i % v.len().max(1))
                .copied()
                .unwrap_or([0.0, 0.0, 1.0])
        };
        let normals = (0..n)
            .map(|i| Vec3::from(cycle(&self.normals, i)))
            .collect();
        let uvs = (0..n)
            .map(|i| {
                Vec2::from(
                    self.uvs
                        .get(i % self.uvs.len().max(1))
                        .copied()
                        .unwrap_or_default(),
                )
            })
            .collect();
        let mut indices = self.indices;
        indices.truncate(indices.len() / 3 * 3);
        if !self.raw_indices {
            if n == 0 {
                indices.clear();
            }
            for i in &mut indices {
                *i %= n.max(1) as u32;
            }
        }
        Primitive {
            positions: self.positions.into_iter().map(Vec3::from).collect(),
            normals,
            uv_sets: vec![uvs],
            indices,
            ..Primitive::empty(if self.top_left {
                UvConvention::TopLeft
            } else {
                UvConvention::BottomLeft
            })
        }
    }
}

/// Every tangent method on an arbitrary mesh: an error, or frames that keep every
/// guarantee.
pub fn tangents(data: &[u8]) {
    let Ok(mesh) = FuzzMesh::arbitrary_take_rest(Unstructured::new(data)) else {
        return;
    };
    check_methods(&mesh.primitive());
}

/// Runs every method on `p` and checks what it returns.
fn check_methods(p: &Primitive) {
    for method in TangentMethod::ALL {
        match tbn_core::generate(p, &TangentOptions::new(method)) {
            Ok(frames) => check_frames(&frames, p, method),
            Err(e) => drop(e.to_string()),
        }
    }
}

fn check_frames(frames: &TangentFrames, p: &Primitive, method: TangentMethod) {
    if let Err(e) = frames.check_guarantees(&p.view(0)) {
        panic!("{method}: {e}");
    }
}

/// A loader's result: an error that formats, or a scene whose primitives validate, whose
/// in-memory images decode or fail cleanly, and on which MikkTSpace keeps its guarantees.
fn check_loaded(loaded: Result<Scene, tbn_core::LoadError>) {
    let scene = match loaded {
        Ok(scene) => scene,
        Err(e) => {
            drop(e.to_string());
            return;
        }
    };
    for (_, p) in scene.primitives() {
        let p = &p.primitive;
        if let Err(e) = p.validate() {
            panic!("the loader returned a primitive that does not validate: {e}");
        }
        if p.uvs(0).is_some() {
            match tbn_core::generate(p, &TangentOptions::new(TangentMethod::MikkTSpace)) {
                Ok(frames) => check_frames(&frames, p, TangentMethod::MikkTSpace),
                Err(e) => drop(e.to_string()),
            }
        }
    }
    for image in &scene.images {
        // Only bytes in the file: a path would read whatever the fuzzer names.
        if let ImageSource::Bytes { bytes, .. } = &image.source
            && bytes.len() <= MAX_DECODED_INPUT
            && let Err(e) = image.decode()
        {
            drop(e.to_string());
        }
    }
}

/// glTF JSON or GLB bytes through `tbn fix`'s writer (to a GLB): an error, or a file that
/// loads again with the same meshes — every corner at the same position — and that a
/// second fix leaves as it is.
pub fn fix(data: &[u8]) {
    use tbn_core::fix::{Container, FixOptions, fix_gltf};
    let path = Path::new("fuzz.gltf");
    let options = FixOptions::default();
    let fixed = match fix_gltf(data, None, path, &options, Container::Glb, None) {
        Ok(f) => f,
        Err(e) => return drop(e.to_string()),
    };
    let before = match tbn_core::loaders::gltf::load_slice(data, None, path) {
        Ok(s) => s,
        Err(e) => panic!("fixed a file that does not load: {e}"),
    };
    let after = match tbn_core::loaders::gltf::load_slice(&fixed.document, None, path) {
        Ok(s) => s,
        Err(e) => panic!("the fixed file does not load: {e}"),
    };
    assert_eq!(before.meshes.len(), after.meshes.len(), "meshes");
    for (m, (a, b)) in before.meshes.iter().zip(&after.meshes).enumerate() {
        assert_eq!(
            a.primitives.len(),
            b.primitives.len(),
            "mesh {m}: primitives"
        );
        for (pa, pb) in a.primitives.iter().zip(&b.primitives) {
            let (pa, pb) = (&pa.primitive, &pb.primitive);
            assert_eq!(pa.indices.len(), pb.indices.len(), "mesh {m}: corners");
            for (&i, &j) in pa.indices.iter().zip(&pb.indices) {
                let (x, y) = (pa.positions[i as usize], pb.positions[j as usize]);
                assert_eq!(
                    x.to_array().map(f32::to_bits),
                    y.to_array().map(f32::to_bits),
                    "mesh {m}: a corner moved"
                );
            }
        }
    }
    match fix_gltf(&fixed.document, None, path, &options, Container::Glb, None) {
        Ok(again) => assert!(!again.changed, "a second fix changed {:?}", again.changes),
        Err(e) => panic!("the fixed file cannot be fixed again: {e}"),
    }
}
