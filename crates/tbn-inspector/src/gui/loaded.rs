//! An asset ready to inspect: the scene as loaded, the scene as shown (its UVs read with
//! the other vertical origin when asked), its diagnostics and its tangent frames.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use tbn_core::Scene;
use tbn_core::diagnostics::PrimitiveDiagnostics;
use tbn_core::tangent_stage::FramesCache;

/// An asset ready to inspect: the scene as loaded, the scene as shown (with the UV origin
/// reinterpreted when asked) and its diagnostics.
pub struct Loaded {
    /// Shown in the title and the controls.
    pub title: String,
    /// Where it came from (`None` for the built-in scene).
    pub path: Option<PathBuf>,
    pub(super) original: Arc<Scene>,
    pub(super) scene: Arc<Scene>,
    pub(super) flip_v: bool,
    pub(super) diagnostics: Vec<PrimitiveDiagnostics>,
    /// The tangent frames of `scene`, shared by the diagnostics, the comparison, picking
    /// and the upload: each method runs once per primitive and UV set.
    pub(super) frames: Arc<FramesCache>,
}

impl Loaded {
    /// The built-in brick scene.
    pub fn builtin() -> Loaded {
        Loaded::new(
            Arc::new(tbn_render::default_scene()),
            "built-in brick scene".to_owned(),
            None,
            false,
        )
    }

    /// Loads and examines a glTF, GLB or OBJ file.
    pub fn from_path(path: &Path) -> Result<Loaded, tbn_core::LoadError> {
        let scene = tbn_core::loaders::load(path)?;
        Ok(Loaded::new(
            Arc::new(scene),
            path.display().to_string(),
            Some(path.to_path_buf()),
            false,
        ))
    }

    /// Examines `original`, with v → 1 − v on every UV set first when `flip_v`.
    pub(super) fn new(
        original: Arc<Scene>,
        title: String,
        path: Option<PathBuf>,
        flip_v: bool,
    ) -> Loaded {
        let scene = if flip_v {
            let mut s = (*original).clone();
            for mesh in &mut s.meshes {
                for p in &mut mesh.primitives {
                    for set in &mut p.primitive.uv_sets {
                        // The other vertical origin: what a tool with the opposite UV
                        // convention reads from the same numbers.
                        for uv in set.iter_mut() {
                            uv.y = 1.0 - uv.y;
                        }
                    }
                }
            }
            Arc::new(s)
        } else {
            original.clone()
        };
        let frames = Arc::new(FramesCache::new());
        let diagnostics = tbn_core::diagnostics::examine_scene_with(&scene, &*frames);
        Loaded {
            title,
            path,
            original,
            scene,
            flip_v,
            diagnostics,
            frames,
        }
    }
}
