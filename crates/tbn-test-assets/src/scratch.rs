//! Scratch folders for tests that write files: fresh and empty when made, removed when
//! dropped (a failing test unwinds through the drop too), so that test runs do not leave
//! folders behind in the system's temporary folder.

use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty folder `tbn-NAME-PID-N` under the system's temporary folder, removed
/// with everything in it when dropped. N counts the folders this process made, so two
/// tests running at once never share one, even under the same name. Dereferences to its
/// [`Path`].
#[derive(Debug)]
pub struct Scratch(PathBuf);

impl Scratch {
    /// Makes the folder, emptying one left by an earlier process with the same id.
    ///
    /// # Panics
    /// When the folder cannot be made (a test cannot go on without it).
    #[must_use]
    pub fn new(name: &str) -> Self {
        static MADE: AtomicUsize = AtomicUsize::new(0);
        let n = MADE.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("tbn-{name}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir)
            .unwrap_or_else(|e| panic!("cannot make {}: {e}", dir.display()));
        Scratch(dir)
    }

    /// The folder.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scratch_folder_is_fresh_and_goes_with_its_guard() {
        let path = {
            let s = Scratch::new("scratch-self-test");
            assert!(s.is_dir());
            assert_eq!(std::fs::read_dir(&s).map(Iterator::count).ok(), Some(0));
            std::fs::write(s.join("a.txt"), "x").expect("writes");
            s.path().to_path_buf()
        };
        assert!(!path.exists(), "{} is left behind", path.display());
        // Two at once under one name are two folders.
        let (a, b) = (Scratch::new("scratch-twice"), Scratch::new("scratch-twice"));
        assert_ne!(a.path(), b.path());
    }
}
