//! OBJ loader (placeholder, being written).
use crate::{LoadError, Scene};
use std::path::Path;
/// Loads an OBJ file.
pub fn load(path: &Path) -> Result<Scene, LoadError> {
    Err(LoadError::UnsupportedFormat {
        path: path.to_owned(),
    })
}
