//! A counting global allocator: current and peak bytes, so a benchmark can report the
//! peak extra memory of one call.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Wraps [`System`] and counts live bytes.
pub struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grow(by: usize) {
    let now = CURRENT.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every method forwards to `System` with the caller's layout and pointer
// unchanged; the counters are plain atomics and never affect the allocation itself.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grow(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grow(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) };
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
            grow(new_size);
        }
        p
    }
}

/// Runs `f` and returns its result with the peak number of bytes allocated above what was
/// live when it started (the returned value's own allocations included).
pub fn peak_extra<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = CURRENT.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let r = f();
    (r, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

/// The minor page faults of this process so far (all its threads), from `/proc/self/stat`;
/// `None` where there is no such file (not Linux). A minor fault is the kernel mapping a
/// page on its first touch, a fresh page zeroed: what a call pays for memory the
/// allocator had to get from the system rather than reuse. Two generators timed on
/// different terms here (one reusing its pages from call to call, the other faulting on
/// every call) are not compared fairly, so the bench reports them per call.
pub fn minor_faults() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    parse_minor_faults(&stat)
}

/// `minflt`, field 10 of a `/proc/PID/stat` line (proc(5)). The second field, the command
/// name in parentheses, may hold spaces and parentheses itself, so the fields are counted
/// from the last `)`: the third field, the state, follows it.
fn parse_minor_faults(stat: &str) -> Option<u64> {
    let (_, after_name) = stat.rsplit_once(')')?;
    after_name.split_whitespace().nth(10 - 3)?.parse().ok()
}

/// Test support: the counters are process-wide, so every test of this binary runs one at a
/// time. A test allocating or freeing beside a measured call moves that call's peak: CI once
/// saw the seed's peak read 0 because another test freed its mesh during the measurement.
#[cfg(test)]
pub mod testing {
    use std::sync::{Mutex, MutexGuard};

    static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

    /// Held for the whole of every test in this binary. A test that failed while holding
    /// it poisons nothing the next one needs, so poisoning is ignored.
    pub fn one_at_a_time() -> MutexGuard<'static, ()> {
        ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::{minor_faults, parse_minor_faults};

    /// Every test of this binary holds [`super::testing::one_at_a_time`]: each `#[test]`
    /// in the crate's sources takes it within the first lines of its body (CI saw the
    /// seed's measured peak fall below its output when a test without it freed memory
    /// beside the measurement).
    #[test]
    fn every_test_runs_one_at_a_time() {
        let _serial = super::testing::one_at_a_time();
        let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut tests = 0;
        for entry in std::fs::read_dir(&src).expect("the crate's sources") {
            let path = entry.expect("a source entry").path();
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let text = std::fs::read_to_string(&path).expect("readable source");
            let lines: Vec<&str> = text.lines().collect();
            for (i, line) in lines.iter().enumerate() {
                if line.trim() != "#[test]" {
                    continue;
                }
                tests += 1;
                let body = &lines[i + 1..(i + 6).min(lines.len())];
                assert!(
                    body.iter().any(|l| l.contains("one_at_a_time()")),
                    "{}:{}: a test without the lock",
                    path.display(),
                    i + 1
                );
            }
        }
        assert!(tests >= 14, "{tests} tests found");
    }

    /// Field 10 is read after the last `)`, whatever the command name holds.
    #[test]
    fn minflt_is_field_ten() {
        let _serial = super::testing::one_at_a_time();
        let line = "4242 (a b) c)) S 1 4242 4242 0 -1 4194560 1234 0 7 0 15 3 0 0 20 0 1 0";
        assert_eq!(parse_minor_faults(line), Some(1234));
        assert_eq!(parse_minor_faults("4242 (x) S 1 2"), None);
        assert_eq!(parse_minor_faults("no name here"), None);
    }

    /// Touching 64 MiB of fresh memory, one byte a page, faults on about every page.
    #[test]
    #[cfg(target_os = "linux")]
    fn fresh_pages_fault_once_each() {
        let _serial = super::testing::one_at_a_time();
        const BYTES: usize = 64 << 20;
        let before = minor_faults().expect("Linux has /proc/self/stat");
        // Zeroed, so it comes straight from the kernel (mmap) untouched.
        let mut fresh = vec![0u8; BYTES];
        for page in fresh.chunks_mut(4096) {
            page[0] = 1;
        }
        std::hint::black_box(&fresh);
        let faults = minor_faults().expect("readable") - before;
        // Transparent huge pages can map 2 MiB at a fault: at least one fault per 2 MiB.
        assert!(
            faults >= (BYTES >> 21) as u64 && faults <= (BYTES / 4096 + 1000) as u64,
            "{faults} faults for {} pages",
            BYTES / 4096
        );
        let again = minor_faults().expect("readable");
        for page in fresh.chunks_mut(4096) {
            page[0] = 2;
        }
        std::hint::black_box(&fresh);
        assert!(
            minor_faults().expect("readable") - again < 100,
            "touched pages fault again"
        );
    }
}
