//! Wavefront OBJ + MTL loader, on top of `tobj`.
//!
//! Each `tobj` model (an `o`/`g` object, split further where `usemtl` changes) becomes one
//! [`Mesh`] with one primitive, placed once at the origin. Objects without triangle faces
//! (only points or lines, which are ignored, or the empty objects `tobj` leaves behind a
//! trailing `usemtl`) give no mesh. A referenced `.mtl` that does not exist is passed over
//! (the scene then has no materials); one that exists but cannot be read or parsed is an
//! error naming the `.mtl`.

use std::cell::RefCell;
use std::collections::HashMap;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec2, Vec3, Vec4};

use super::{MAX_ELEMENTS, finish_primitive};
use crate::error::{LoadError, MeshError};
use crate::mesh::{
    Image, ImageSource, Instance, Material, Mesh, MeshPrimitive, NormalTexture, Primitive, Sampler,
    Scene, SourceFormat, TextureRef, UvConvention,
};

/// Loads an `.obj` file and the `.mtl` libraries it names (relative to its folder).
pub fn load(path: &Path) -> Result<Scene, LoadError> {
    let text = std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_owned(),
        source,
    })?;
    let dir = path.parent().unwrap_or(Path::new(""));
    load_slice(&text, dir, path, &|mtl| std::fs::read(mtl))
}

/// Loads OBJ text already in memory. The `.mtl` libraries it names are resolved against
/// `dir` and read with `read` (a library `read` reports as `NotFound` is passed over);
/// images are only named, not read. `path` names the file in every error.
pub fn load_slice(
    text: &[u8],
    dir: &Path,
    path: &Path,
    read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<Scene, LoadError> {
    let malformed = |path: &Path, message: String| LoadError::MalformedObj {
        path: path.to_owned(),
        message,
    };
    check_face_indices(text).map_err(|m| malformed(path, m))?;

    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // The first problem with a material library, reported after parsing, and the library
    // each loaded material came from (tobj appends them in load order), for messages.
    let mtl_failure: RefCell<Option<LoadError>> = RefCell::new(None);
    let mtl_sources: RefCell<Vec<PathBuf>> = RefCell::new(Vec::new());
    // `tobj` can panic on some malformed input; that must surface as an error, not a crash.
    let parsed = catch_unwind(AssertUnwindSafe(|| {
        let mut text = text;
        tobj::load_obj_buf(&mut text, &options, |mtl| {
            load_mtl(&dir.join(mtl), read, &mtl_failure, &mtl_sources)
        })
    }));
    let (models, materials) = match parsed {
        Err(_) => {
            return Err(malformed(
                path,
                "the OBJ parser failed on malformed input".into(),
            ));
        }
        Ok(Err(e)) => return Err(malformed(path, e.to_string())),
        Ok(Ok(result)) => result,
    };
    if let Some(failure) = mtl_failure.into_inner() {
        return Err(failure);
    }
    let materials = materials.map_err(|e| malformed(path, format!("material library: {e}")))?;

    let mtl_sources = mtl_sources.into_inner();
    let mut images = ImageTable::new(dir);
    let materials = materials
        .iter()
        .enumerate()
        .map(|(i, m)| {
            convert_material(m, &mut images)
                .map_err(|message| malformed(mtl_sources.get(i).map_or(path, |p| p), message))
        })
        .collect::<Result<Vec<_>, _>>()?;

    let mut meshes = Vec::with_capacity(models.len());
    for model in models {
        if model.mesh.indices.is_empty() && model.mesh.positions.is_empty() {
            continue;
        }
        let mesh_index = meshes.len();
        let primitive = convert_mesh(&model.mesh, materials.len())
            .and_then(finish_primitive)
            .map_err(|source| LoadError::Primitive {
                path: path.to_owned(),
                mesh: mesh_index,
                primitive: 0,
                source,
            })?;
        meshes.push(Mesh {
            name: Some(model.name),
            primitives: vec![MeshPrimitive {
                index: 0,
                primitive,
            }],
        });
    }
    let instances = (0..meshes.len())
        .map(|mesh| Instance {
            mesh,
            transform: Mat4::IDENTITY,
        })
        .collect();
    Ok(Scene {
        format: SourceFormat::Obj,
        meshes,
        materials,
        images: images.images,
        instances,
        skipped: Vec::new(),
    })
}

/// Refuses face indices that `tobj` would turn into out-of-range `usize` arithmetic: a
/// relative (negative) index reaching before the first element, and absurdly large ones.
fn check_face_indices(text: &[u8]) -> Result<(), String> {
    const LIMIT: i64 = MAX_ELEMENTS as i64;
    let mut counts = [0i64; 3]; // v, vt, vn so far
    for (number, line) in text.split(|&b| b == b'\n').enumerate() {
        let line = String::from_utf8_lossy(line);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") | Some("l") => {
                for word in words {
                    for (slot, part) in word.split('/').enumerate() {
                        let (Some(&count), Ok(index)) = (counts.get(slot), part.parse::<i64>())
                        else {
                            continue; // empty or malformed: tobj reports those
                        };
                        if index > LIMIT || (index < 0 && index.saturating_add(count) < 0) {
                            return Err(format!(
                                "line {}: face index {index} is out of range",
                                number + 1
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Refuses MTL colour lines with fewer than three values (`tobj` would panic on them).
fn check_mtl(text: &str) -> Result<(), String> {
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next()
            && words.count() < 3
        {
            return Err(format!("line {}: {key} needs three values", number + 1));
        }
    }
    Ok(())
}

/// The material loader handed to `tobj`: a missing file gives no materials; any other
/// failure is recorded in `failure` (first one wins) and reported by [`load`]. Each
/// material loaded adds `path` to `sources`.
fn load_mtl(
    path: &Path,
    read: &dyn Fn(&Path) -> std::io::Result<Vec<u8>>,
    failure: &RefCell<Option<LoadError>>,
    sources: &RefCell<Vec<PathBuf>>,
) -> tobj::MTLLoadResult {
    let record = |error: LoadError| {
        let mut slot = failure.borrow_mut();
        if slot.is_none() {
            *slot = Some(error);
        }
    };
    let malformed = |message: String| LoadError::MalformedObj {
        path: path.to_owned(),
        message,
    };
    let bytes = match read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok((Vec::new(), HashMap::new()));
        }
        Err(source) => {
            record(LoadError::Io {
                path: path.to_owned(),
                source,
            });
            return Err(tobj::LoadError::OpenFileFailed);
        }
    };
    let Ok(text) = String::from_utf8(bytes) else {
        record(malformed("not UTF-8 text".into()));
        return Err(tobj::LoadError::ReadError);
    };
    if let Err(message) = check_mtl(&text) {
        record(malformed(message));
        return Err(tobj::LoadError::MaterialParseError);
    }
    match catch_unwind(|| tobj::load_mtl_buf(&mut text.as_bytes())) {
        Ok(Ok(result)) => {
            let mut sources = sources.borrow_mut();
            sources.extend(std::iter::repeat_n(path.to_owned(), result.0.len()));
            Ok(result)
        }
        Ok(Err(e)) => {
            record(malformed(e.to_string()));
            Err(e)
        }
        Err(_) => {
            record(malformed("the MTL parser failed on malformed input".into()));
            Err(tobj::LoadError::MaterialParseError)
        }
    }
}

/// Images referenced by the materials, deduplicated by resolved path.
struct ImageTable<'a> {
    dir: &'a Path,
    images: Vec<Image>,
    by_path: HashMap<PathBuf, usize>,
}

impl<'a> ImageTable<'a> {
    fn new(dir: &'a Path) -> Self {
        ImageTable {
            dir,
            images: Vec::new(),
            by_path: HashMap::new(),
        }
    }

    /// The index of the image at `file` (as written in the MTL, relative to the OBJ).
    fn add(&mut self, file: &str) -> usize {
        let mut path = self.dir.join(file);
        // Files written on Windows often use backslashes.
        if !path.exists() && file.contains('\\') {
            let alternative = self.dir.join(file.replace('\\', "/"));
            if alternative.exists() {
                path = alternative;
            }
        }
        if let Some(&index) = self.by_path.get(&path) {
            return index;
        }
        let index = self.images.len();
        self.images.push(Image {
            name: Some(file.to_owned()),
            source: ImageSource::Path(path.clone()),
        });
        self.by_path.insert(path, index);
        index
    }
}

/// A texture statement's value: the file name and the options that matter here.
#[derive(Debug, PartialEq)]
struct TextureSpec<'a> {
    /// The file name; may contain spaces.
    file: &'a str,
    /// `-bm`, the bump multiplier.
    bump_multiplier: Option<f32>,
    /// `-clamp on`: texture coordinates are clamped to [0, 1] instead of repeating.
    clamp: bool,
}

impl TextureSpec<'_> {
    /// The sampler the options ask for: MTL textures repeat unless `-clamp on`.
    fn sampler(&self) -> Sampler {
        if self.clamp {
            Sampler::CLAMP
        } else {
            Sampler::default()
        }
    }
}

/// Splits MTL texture options (`-bm 1.0 -s 1 1 1 file.png`) from the file name. Options
/// other than `-bm` and `-clamp` are skipped with their arguments; the rest of the line, spaces
/// included, is the file name.
fn parse_texture_spec(spec: &str) -> Result<TextureSpec<'_>, String> {
    /// The next whitespace-separated word of `rest`, and what follows it.
    fn next_word(rest: &str) -> Option<(&str, &str)> {
        let rest = rest.trim_start();
        if rest.is_empty() {
            return None;
        }
        let end = rest.find(char::is_whitespace).unwrap_or(rest.len());
        Some(rest.split_at(end))
    }
    let mut rest = spec;
    let mut bump_multiplier = None;
    let mut clamp = false;
    while let Some((word, after)) = next_word(rest) {
        let (min_args, max_args) = match word {
            "-o" | "-s" | "-t" => (1, 3),
            "-mm" => (2, 2),
            "-bm" | "-blendu" | "-blendv" | "-clamp" | "-cc" | "-imfchan" | "-texres"
            | "-boost" | "-type" => (1, 1),
            _ => break,
        };
        rest = after;
        let mut args = Vec::new();
        while args.len() < max_args {
            let Some((arg, after)) = next_word(rest) else {
                break;
            };
            // Numeric options take numbers only, so a file name can follow fewer of them.
            let numeric = matches!(word, "-o" | "-s" | "-t" | "-mm" | "-bm" | "-boost");
            if numeric && arg.parse::<f32>().is_err() && args.len() >= min_args {
                break;
            }
            args.push(arg);
            rest = after;
        }
        if args.len() < min_args {
            return Err(format!("texture option {word} needs {min_args} value(s)"));
        }
        if word == "-bm" {
            let value = args
                .first()
                .and_then(|a| a.parse::<f32>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("-bm {:?} is not a finite number", args.first()))?;
            bump_multiplier = Some(value);
        }
        if word == "-clamp" {
            clamp = args.first().is_some_and(|a| a.eq_ignore_ascii_case("on"));
        }
    }
    let file = rest.trim();
    if file.is_empty() {
        return Err(format!("texture statement {spec:?} names no file"));
    }
    Ok(TextureSpec {
        file,
        bump_multiplier,
        clamp,
    })
}

fn convert_material(
    material: &tobj::Material,
    images: &mut ImageTable<'_>,
) -> Result<Material, String> {
    let context = |m: String| format!("material {:?}: {m}", material.name);
    let alpha = material
        .dissolve
        .or_else(|| {
            let tr = material
                .unknown_param
                .get("Tr")?
                .trim()
                .parse::<f32>()
                .ok()?;
            Some(1.0 - tr)
        })
        .unwrap_or(1.0);
    let rgb = material.diffuse.unwrap_or([1.0; 3]);
    let base_color_factor = Vec4::new(rgb[0], rgb[1], rgb[2], alpha);
    if !base_color_factor.is_finite() {
        return Err(context("Kd or d is not finite".into()));
    }
    let base_color_texture = match &material.diffuse_texture {
        None => None,
        Some(spec) => {
            let spec = parse_texture_spec(spec).map_err(context)?;
            Some(TextureRef {
                image: images.add(spec.file),
                tex_coord: 0,
                transform: None,
                sampler: spec.sampler(),
            })
        }
    };
    let normal_spec = material
        .normal_texture
        .as_deref()
        .or_else(|| material.unknown_param.get("norm").map(String::as_str));
    let normal_texture = match normal_spec {
        None => None,
        Some(spec) => {
            let spec = parse_texture_spec(spec).map_err(context)?;
            Some(NormalTexture {
                texture: TextureRef {
                    image: images.add(spec.file),
                    tex_coord: 0,
                    transform: None,
                    sampler: spec.sampler(),
                },
                scale: spec.bump_multiplier.unwrap_or(1.0),
            })
        }
    };
    Ok(Material {
        name: Some(material.name.clone()),
        base_color_factor,
        base_color_texture,
        normal_texture,
        double_sided: false,
        ..Default::default()
    })
}

/// `flat` as `N`-vectors, one per vertex, or the count error for `attribute`.
fn per_vertex<const N: usize, T>(
    flat: &[f32],
    vertices: usize,
    attribute: &str,
    make: impl Fn([f32; N]) -> T,
) -> Result<Vec<T>, MeshError> {
    if !flat.len().is_multiple_of(N) || flat.len() / N != vertices {
        return Err(MeshError::AttributeCount {
            attribute: attribute.to_owned(),
            count: flat.len().div_ceil(N),
            expected: vertices,
        });
    }
    Ok(flat
        .chunks_exact(N)
        .filter_map(|c| <[f32; N]>::try_from(c).ok())
        .map(make)
        .collect())
}

fn convert_mesh(mesh: &tobj::Mesh, material_count: usize) -> Result<Primitive, MeshError> {
    let vertices = mesh.positions.len() / 3;
    if vertices > MAX_ELEMENTS {
        return Err(MeshError::TooLarge {
            what: "vertices",
            count: vertices,
            limit: MAX_ELEMENTS,
        });
    }
    let positions = per_vertex(&mesh.positions, vertices, "POSITION", Vec3::from)?;
    let normals = if mesh.normals.is_empty() {
        Vec::new()
    } else {
        per_vertex(&mesh.normals, vertices, "NORMAL", Vec3::from)?
    };
    let uv_sets = if mesh.texcoords.is_empty() {
        Vec::new()
    } else {
        vec![per_vertex(
            &mesh.texcoords,
            vertices,
            "TEXCOORD_0",
            Vec2::from,
        )?]
    };
    Ok(Primitive {
        positions,
        normals,
        normals_reconstructed: false,
        uv_sets,
        uv_convention: UvConvention::BottomLeft,
        tangents: None,
        indices: mesh.indices.clone(),
        material: mesh.material_id.filter(|&m| m < material_count),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(file: &str, bump_multiplier: Option<f32>) -> TextureSpec<'_> {
        TextureSpec {
            file,
            bump_multiplier,
            clamp: false,
        }
    }

    #[test]
    fn texture_options() {
        assert_eq!(
            parse_texture_spec("-bm 1.000000 Avocado_normal.png"),
            Ok(spec("Avocado_normal.png", Some(1.0)))
        );
        assert_eq!(
            parse_texture_spec("cube-normal.png"),
            Ok(spec("cube-normal.png", None))
        );
        // `-clamp on` clamps the texture coordinates (MTL: "-clamp on | off").
        let clamped = parse_texture_spec("-s 2 2 -o 0.5 -bm 0.25 -clamp on My Normal Map.png");
        assert_eq!(
            clamped,
            Ok(TextureSpec {
                clamp: true,
                ..spec("My Normal Map.png", Some(0.25))
            })
        );
        assert_eq!(clamped.map(|s| s.sampler()), Ok(Sampler::CLAMP));
        assert_eq!(
            parse_texture_spec("-clamp off a.png").map(|s| s.sampler()),
            Ok(Sampler::default())
        );
        assert_eq!(
            parse_texture_spec(
                "-s 1 1 1 -mm 0 1 -imfchan r -type sphere -texres 512 -blendu off -blendv on -cc off -boost 2 -t 0 0 0 a.png"
            ),
            Ok(spec("a.png", None))
        );
        // `-o` takes up to three numbers; a file name may follow after one.
        assert_eq!(
            parse_texture_spec("-o 0.5 12.png"),
            Ok(spec("12.png", None))
        );
        assert!(parse_texture_spec("-bm").is_err());
        assert!(parse_texture_spec("-bm x a.png").is_err());
        assert!(parse_texture_spec("-bm nan a.png").is_err());
        assert!(parse_texture_spec("-bm 2").is_err());
        assert!(parse_texture_spec("   ").is_err());
    }

    #[test]
    fn face_index_check() {
        assert!(check_face_indices(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf -1 -2 -3\n").is_ok());
        assert!(check_face_indices(b"v 0 0 0\nf -2 1 1\n").is_err());
        assert!(check_face_indices(b"v 0 0 0\nvt 0 0\nf 1/-5 1/1 1/1\n").is_err());
        assert!(check_face_indices(b"f 99999999999999999 1 1\n").is_err());
        assert!(check_face_indices(b"f 1//1 2//-1 3\n").is_err());
    }

    #[test]
    fn mtl_check() {
        assert!(check_mtl("newmtl a\nKd 1 1 1\n").is_ok());
        assert!(check_mtl("newmtl a\nKd 1\n").is_err());
    }
}
