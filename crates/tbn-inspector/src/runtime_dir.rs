//! A private `XDG_RUNTIME_DIR` for a process started without one (a container, ssh, CI).
//!
//! Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` looks for the Wayland
//! compositor's GPU each time the GPUs are listed, and Mesa 22 (Debian 12's) does so
//! whenever the instance enables `VK_KHR_wayland_surface`, which wgpu's instances do (the
//! headless one of `tbn render` too); later Mesa first checks `WAYLAND_DISPLAY`. Its
//! `wl_display_connect(NULL)` makes libwayland-client print "error: XDG_RUNTIME_DIR is
//! invalid or not set in the environment." when that variable is unset or not an absolute
//! path: twice for `tbn render`, four times for the inspector's window. Without the variable
//! there is no compositor to find anyway. With it naming an empty directory of ours the
//! connection finds no socket and fails quietly, and the layer goes on as before
//! (`NODEVICE_SELECT=1` silences it too, but would also drop the layer's choice of GPU on
//! machines with several). A desktop session sets the variable itself, so nothing changes
//! there.

use std::path::PathBuf;

/// The runtime directory made for this process; removed when dropped (a process killed,
/// or ended by `std::process::exit`, leaves it behind, empty).
pub(crate) struct RuntimeDir(PathBuf);

impl Drop for RuntimeDir {
    fn drop(&mut self) {
        // Ours alone (created fresh, mode 0700), so whatever is in it can go.
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Sets `XDG_RUNTIME_DIR` to a fresh private directory when it is unset or not absolute,
/// and returns that directory (to be kept until the process ends). Does nothing unless the
/// process has a single thread, since changing the environment while another thread may
/// read it is undefined behaviour; call it first thing in `main`.
pub(crate) fn ensure() -> Option<RuntimeDir> {
    #[cfg(target_os = "linux")]
    {
        let usable =
            std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| PathBuf::from(d).is_absolute());
        if usable || !single_threaded() {
            return None;
        }
        let dir = private_dir(&std::env::temp_dir())?;
        set_runtime_dir(&dir);
        Some(RuntimeDir(dir))
    }
    #[cfg(not(target_os = "linux"))]
    None
}

/// A new directory in `base` that only this user may enter (mode 0700); a name left by an
/// earlier process with the same id is not reused.
#[cfg(target_os = "linux")]
fn private_dir(base: &std::path::Path) -> Option<PathBuf> {
    use std::os::unix::fs::DirBuilderExt;
    let pid = std::process::id();
    (0..8)
        .map(|n| base.join(format!("tbn-runtime-{pid}-{n}")))
        .find(|d| std::fs::DirBuilder::new().mode(0o700).create(d).is_ok())
}

/// Whether this process has exactly one thread (Linux: its tasks in `/proc`).
#[cfg(target_os = "linux")]
fn single_threaded() -> bool {
    std::fs::read_dir("/proc/self/task").is_ok_and(|tasks| tasks.count() == 1)
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn set_runtime_dir(dir: &std::path::Path) {
    // SAFETY: `ensure` checked that no other thread exists, so nothing reads or writes the
    // environment concurrently.
    unsafe { std::env::set_var("XDG_RUNTIME_DIR", dir) };
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use std::os::unix::fs::PermissionsExt;

    use super::*;

    #[test]
    fn the_directory_is_private_and_fresh() {
        let base = std::env::temp_dir().join(format!("tbn-runtime-test-{}", std::process::id()));
        std::fs::create_dir_all(&base).expect("temp dir");
        let a = private_dir(&base).expect("a directory");
        let b = private_dir(&base).expect("another");
        assert_ne!(a, b, "an existing name is not reused");
        let mode = std::fs::metadata(&a).expect("exists").permissions().mode();
        assert_eq!(mode & 0o777, 0o700, "{mode:o}");
        drop(RuntimeDir(a.clone()));
        assert!(!a.exists());
        std::fs::remove_dir_all(&base).ok();
    }

    #[test]
    fn with_other_threads_the_environment_is_left_alone() {
        // The test harness runs this on a thread of its own.
        assert!(!single_threaded());
        let before = std::env::var_os("XDG_RUNTIME_DIR");
        assert!(ensure().is_none());
        assert_eq!(std::env::var_os("XDG_RUNTIME_DIR"), before);
    }
}
