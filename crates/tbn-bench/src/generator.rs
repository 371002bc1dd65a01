//! What a row measures: one of our methods or a peer, its precision and thread count, and
//! how one call is timed.

use std::time::Instant;

use anyhow::{Context, Result};
use glam::Vec4;
use serde::{Deserialize, Serialize};
use tbn_core::{FaceWeighting, Precision, TangentFrames, TangentMethod, TangentOptions};

use crate::alloc;
use crate::meshes::BenchMesh;
use crate::peers::Peer;

/// A tangent generator: ours (by [`TangentMethod`]), our per-corner entry point, or a peer.
/// Serialised as its name (`mikktspace`, `mikktspace-corners`, `meshopt-compatible`…).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Generator {
    /// `tbn_core::generate` with this method.
    Ours(TangentMethod),
    /// `tbn_core::generate_corners`: one frame per corner, no split
    /// bookkeeping, for callers who re-index themselves.
    MikkTSpaceCorners,
    /// A peer, fed the same data.
    Peer(Peer),
}

/// The name of [`Generator::MikkTSpaceCorners`].
const CORNERS: &str = "mikktspace-corners";

impl Generator {
    /// The name in the JSON and the tables.
    pub fn name(self) -> &'static str {
        match self {
            Generator::Ours(m) => m.name(),
            Generator::MikkTSpaceCorners => CORNERS,
            Generator::Peer(p) => p.name(),
        }
    }

    /// Parses [`Generator::name`].
    pub fn from_name(s: &str) -> Option<Generator> {
        if s == CORNERS {
            return Some(Generator::MikkTSpaceCorners);
        }
        if let Some(p) = Peer::ALL.into_iter().find(|p| p.name() == s) {
            return Some(Generator::Peer(p));
        }
        s.parse().ok().map(Generator::Ours)
    }

    /// The generator every other row is compared with: the C MikkTSpace.
    pub const REFERENCE: Generator = Generator::Peer(Peer::MikkTSpaceC);
}

impl Serialize for Generator {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Generator {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Generator::from_name(&s)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown generator `{s}`")))
    }
}

/// One configuration to measure.
#[derive(Clone, Copy, Debug)]
pub struct Variant {
    /// What runs.
    pub generator: Generator,
    /// f32 or f64 (ours only).
    pub precision: Precision,
    /// Rayon threads (ours only; the peers are single-threaded).
    pub threads: usize,
}

/// Every row of a mesh, in table order.
pub fn variants() -> Vec<Variant> {
    let mut v = Vec::new();
    let one = |generator, precision, threads| Variant {
        generator,
        precision,
        threads,
    };
    let ours = Generator::Ours;
    for p in [Precision::F32, Precision::F64] {
        v.push(one(ours(TangentMethod::Seed), p, 1));
        for w in [
            FaceWeighting::Uniform,
            FaceWeighting::Area,
            FaceWeighting::Angle,
        ] {
            v.push(one(ours(TangentMethod::Lengyel(w)), p, 1));
        }
    }
    v.push(one(ours(TangentMethod::MikkTSpace), Precision::F32, 1));
    v.push(one(ours(TangentMethod::MikkTSpace), Precision::F32, 2));
    v.push(one(Generator::MikkTSpaceCorners, Precision::F32, 1));
    v.push(one(
        ours(TangentMethod::MikkTSpaceReference),
        Precision::F32,
        1,
    ));
    v.push(one(ours(TangentMethod::Basis), Precision::F32, 1));
    for p in Peer::ALL {
        v.push(one(Generator::Peer(p), Precision::F32, 1));
    }
    v
}

/// What a generator returns.
pub enum Output {
    /// Ours: split vertices and their index list.
    Frames(TangentFrames),
    /// Per-corner frames (peers, and our per-corner entry point).
    Corners(Vec<Vec4>),
}

impl Output {
    /// The frame of corner `c`; `indices` is the index list the output was made from.
    pub fn corner(&self, indices: &[u32], c: usize) -> Vec4 {
        match self {
            Output::Frames(f) => f.corner(indices, c),
            Output::Corners(v) => v[c],
        }
    }

    /// Corners.
    pub fn len(&self) -> usize {
        match self {
            Output::Frames(f) => f.corner_count,
            Output::Corners(v) => v.len(),
        }
    }

    /// A 64-bit FNV-1a hash of the output's bits (tangents, then the whole index list over
    /// the output vertices of split output, `indices` with the remap applied), so that two
    /// builds can be shown to give the same bits: `profile` prints it.
    pub fn digest(&self, indices: &[u32]) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u32| {
            for b in x.to_le_bytes() {
                h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
            }
        };
        let tangents: &[Vec4] = match self {
            Output::Frames(f) => &f.tangents,
            Output::Corners(v) => v,
        };
        tangents
            .iter()
            .flat_map(|t| t.to_array())
            .for_each(|x| eat(x.to_bits()));
        if let Output::Frames(f) = self {
            (0..f.corner_count).for_each(|c| eat(f.corner_vertex(indices, c)));
        }
        h
    }

    /// Bitwise equality of two outputs (tangents and index list).
    pub fn bitwise_eq(&self, other: &Output) -> bool {
        let bits = |v: &[Vec4]| -> Vec<[u32; 4]> {
            v.iter().map(|t| t.to_array().map(f32::to_bits)).collect()
        };
        match (self, other) {
            (Output::Frames(a), Output::Frames(b)) => {
                a.remapped == b.remapped
                    && a.copy_of == b.copy_of
                    && bits(&a.tangents) == bits(&b.tangents)
            }
            (Output::Corners(a), Output::Corners(b)) => bits(a) == bits(b),
            _ => false,
        }
    }
}

/// One call of `v` on `mesh` (UV set 0).
pub fn generate(mesh: &BenchMesh, v: Variant) -> Result<Output> {
    let p = &mesh.primitive;
    Ok(match v.generator {
        Generator::Ours(method) => {
            let options = TangentOptions {
                method,
                uv_set: 0,
                precision: v.precision,
            };
            Output::Frames(tbn_core::generate(p, &options)?)
        }
        Generator::MikkTSpaceCorners => {
            Output::Corners(tbn_core::generate_corners(p.view(0))?.tangents)
        }
        Generator::Peer(peer) => Output::Corners(peer.generate(p)),
    })
}

/// How one variant ran.
#[derive(Debug)]
pub struct Timing {
    /// Runs timed after the warm-up.
    pub runs: usize,
    /// Median wall time, ms.
    pub median_ms: f64,
    /// Each timed call's wall time, ms, in the order of the calls (of the rounds, for
    /// [`measure_interleaved`]).
    pub round_ms: Vec<f64>,
    /// Peak extra bytes of the warm-up call.
    pub peak: usize,
    /// Minor page faults per timed call, on average (see [`alloc::minor_faults`]); `None`
    /// where they cannot be counted.
    pub faults_per_call: Option<f64>,
}

/// Counts the minor page faults of timed calls (each one's, not the time between them).
#[derive(Default)]
struct Faults {
    total: u64,
    calls: usize,
    /// Some count could not be read.
    uncounted: bool,
}

impl Faults {
    /// `f()`, its faults counted.
    fn count<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let before = alloc::minor_faults();
        let r = f();
        match (before, alloc::minor_faults()) {
            (Some(b), Some(a)) => self.total += a.saturating_sub(b),
            _ => self.uncounted = true,
        }
        self.calls += 1;
        r
    }

    /// The mean over the calls counted; `None` before any, or where a count failed.
    fn per_call(&self) -> Option<f64> {
        (!self.uncounted && self.calls > 0).then(|| self.total as f64 / self.calls as f64)
    }
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("thread pool")
}

/// How long every thread of a multi-thread row's pool spins, untimed, before each of the
/// row's timed calls in [`measure_interleaved`]. Every other row is single-threaded, so a
/// multi-thread row starts after hundreds of milliseconds in which one core of this VM
/// was idle, and then the idle core ran at about half speed for tens of milliseconds: a
/// 2-thread ToyCar call took 16–18 ms after 200 ms of one busy thread, 8–13 ms without
/// it, and 10–13 ms after 50–200 ms of spinning on both (issue 11's notes). That timed
/// the host's idle core, not the row's scaling.
pub const MULTI_THREAD_WARM_UP: std::time::Duration = std::time::Duration::from_millis(100);

/// Spins every thread of `pool` for [`MULTI_THREAD_WARM_UP`] at once; returns the
/// threads' indices, in order.
fn warm_up(pool: &rayon::ThreadPool) -> Vec<usize> {
    pool.broadcast(|ctx| {
        let t = Instant::now();
        while t.elapsed() < MULTI_THREAD_WARM_UP {
            std::hint::spin_loop();
        }
        ctx.index()
    })
}

/// Times `runs` calls after a warm-up (which also measures the memory) on a pool of
/// `v.threads` threads; returns the timing and the last output.
pub fn measure(mesh: &BenchMesh, v: Variant, runs: usize) -> Result<(Timing, Output)> {
    let pool = pool(v.threads)?;
    pool.install(|| -> Result<_> {
        let (out, peak) = alloc::peak_extra(|| generate(mesh, v));
        let mut out = out?;
        let mut times = Vec::with_capacity(runs);
        let mut faults = Faults::default();
        for _ in 0..runs {
            drop(out);
            out = faults.count(|| -> Result<_> {
                let t = Instant::now();
                let out = generate(mesh, v)?;
                times.push(t.elapsed().as_secs_f64() * 1e3);
                Ok(out)
            })?;
        }
        let timing = Timing {
            runs,
            median_ms: median(&times),
            round_ms: times,
            peak,
            faults_per_call: faults.per_call(),
        };
        Ok((timing, out))
    })
}

/// The median of `values` (the upper one of an even count); NaN for none.
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Every variant of `variants` on `mesh`, timed in rounds: each round times one call of
/// every variant in turn, so that a few seconds of contention on the host (a shared VM's
/// neighbours) fall on every variant alike instead of on one row, and the ratios the
/// targets are stated in compare calls made side by side (the report pairs them round by
/// round). Each round takes the variants in its own order ([`round_order`]), so that no
/// variant always follows the same one: the call before leaves a call its caches and its
/// allocator's heap (in `profile`, meshopt-compatible on ToyCar faulted 182 pages a call
/// after the C reference, 2 587 after lengyel-angle). First, each variant's warm-up call measures its peak
/// memory and gives the output `inspect` is called with. Returns each variant's timing,
/// in the order of `variants`.
pub fn measure_interleaved(
    mesh: &BenchMesh,
    variants: &[Variant],
    runs: usize,
    mut inspect: impl FnMut(usize, Output) -> Result<()>,
) -> Result<Vec<Timing>> {
    let pools: Vec<rayon::ThreadPool> = variants
        .iter()
        .map(|v| pool(v.threads))
        .collect::<Result<_>>()?;
    let mut peaks = Vec::with_capacity(variants.len());
    for (k, (&v, pool)) in variants.iter().zip(&pools).enumerate() {
        let (out, peak) = pool.install(|| alloc::peak_extra(|| generate(mesh, v)));
        inspect(k, out?)?;
        peaks.push(peak);
    }
    let mut times = vec![Vec::with_capacity(runs); variants.len()];
    let mut faults: Vec<Faults> = variants.iter().map(|_| Faults::default()).collect();
    for round in 0..runs {
        for k in round_order(round, variants.len()) {
            let (v, pool) = (variants[k], &pools[k]);
            if v.threads > 1 {
                warm_up(pool);
            }
            let ms = faults[k].count(|| {
                pool.install(|| -> Result<f64> {
                    let t = Instant::now();
                    let out = generate(mesh, v)?;
                    let ms = t.elapsed().as_secs_f64() * 1e3;
                    drop(out);
                    Ok(ms)
                })
            })?;
            times[k].push(ms);
        }
    }
    Ok(times
        .iter_mut()
        .zip(peaks)
        .zip(&faults)
        .map(|((t, peak), faults)| Timing {
            runs,
            median_ms: median(t),
            round_ms: std::mem::take(t),
            peak,
            faults_per_call: faults.per_call(),
        })
        .collect())
}

/// The order round `round` of [`measure_interleaved`] takes `n` variants in: the rows of a
/// Williams design, so that each variant follows every other equally often. Row `r` is
/// `0, 1, n−1, 2, n−2, …` plus `r` (mod `n`); for even `n`, rounds `0..n` put every
/// variant right after every other exactly once; for odd `n`, rounds `n..2n` are those
/// rows reversed, and rounds `0..2n` put each after each other exactly twice. Then the
/// rounds repeat. (Rotating one order instead, each round starting one variant later,
/// leaves every variant after the same one in all rounds but one.)
pub fn round_order(round: usize, n: usize) -> Vec<usize> {
    let period = if n.is_multiple_of(2) { n } else { 2 * n };
    let r = round % period.max(1);
    let mut order: Vec<usize> = (0..n)
        .map(|i| {
            let w = if i % 2 == 1 { i.div_ceil(2) } else { n - i / 2 };
            (w + r) % n
        })
        .collect();
    if r >= n {
        order.reverse();
    }
    order
}

#[cfg(test)]
mod tests {
    use tbn_core::{Precision, TangentMethod};

    use super::{Generator, Output, Variant, measure_interleaved};
    use crate::meshes;

    /// The warm-up spins every thread of the pool, for at least the warm-up.
    #[test]
    fn warm_up_spins_every_thread() {
        // Its threads' stacks fault pages, which the fault-counting tests must not see.
        let _serial = crate::alloc::testing::one_at_a_time();
        let pool = super::pool(2).expect("pool");
        let start = std::time::Instant::now();
        assert_eq!(super::warm_up(&pool), [0, 1]);
        assert!(start.elapsed() >= super::MULTI_THREAD_WARM_UP);
    }

    /// Every round takes every variant once, and a full period of rounds puts every
    /// variant right after every other equally often: once each in 16 rounds of 16 rows
    /// (the bench's small meshes), twice each in 10 rounds of 5 (the 4M-triangle meshes'
    /// rows); in the bench's 21 rounds of 16 rows, at most twice. Rotating one order
    /// fails this: each variant followed the same one in all rounds but one.
    #[test]
    fn rounds_put_every_variant_after_every_other() {
        let _serial = crate::alloc::testing::one_at_a_time();
        for (rounds, n, each) in [
            (16, 16, Some(1)),
            (10, 5, Some(2)),
            (21, 16, None),
            (2, 2, Some(1)),
            (1, 1, None),
        ] {
            // after[j][k]: rounds in which variant k came right after j.
            let mut after = vec![vec![0usize; n]; n];
            for r in 0..rounds {
                let order = super::round_order(r, n);
                let mut sorted = order.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "round {r}");
                for pair in order.windows(2) {
                    after[pair[0]][pair[1]] += 1;
                }
            }
            for (j, row) in after.iter().enumerate() {
                for (k, &c) in row.iter().enumerate() {
                    match each {
                        _ if j == k => assert_eq!(c, 0),
                        Some(each) => assert_eq!(c, each, "{rounds}×{n}: {k} after {j}"),
                        None => assert!((1..=2).contains(&c), "{rounds}×{n}: {k} after {j}: {c}"),
                    }
                }
            }
        }
    }

    /// Interleaved rounds time every variant, in order, and hand each variant's warm-up
    /// output to `inspect` in order: the seed's frames (no split) and the peer's corners.
    #[test]
    fn interleaved_rounds_time_every_variant() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let mesh = meshes::torus(2_000, false);
        let variants = [
            Variant {
                generator: Generator::Ours(TangentMethod::Seed),
                precision: Precision::F32,
                threads: 1,
            },
            Variant {
                generator: Generator::Peer(crate::peers::Peer::MeshoptCompatible),
                precision: Precision::F32,
                threads: 1,
            },
        ];
        let mut seen = Vec::new();
        let timings = measure_interleaved(&mesh, &variants, 3, |k, out| {
            seen.push((k, matches!(out, Output::Frames(_)), out.len()));
            Ok(())
        })
        .expect("measures");
        let corners = mesh.primitive.indices.len();
        assert_eq!(seen, vec![(0, true, corners), (1, false, corners)]);
        assert_eq!(timings.len(), 2);
        for t in &timings {
            assert_eq!(t.runs, 3);
            assert_eq!(t.round_ms.len(), 3);
            assert!(t.round_ms.iter().all(|ms| ms.is_finite() && *ms > 0.0));
            assert!(
                t.median_ms.is_finite() && t.median_ms > 0.0,
                "{}",
                t.median_ms
            );
        }
        // The seed's peak is its output (one Vec4 per vertex), counted by the allocator,
        // less what the harness's own thread may free beside the measurement (it winds up
        // the test before this one while this one runs; CI once read 16 556 bytes of a
        // 16 560-byte output), and not much more.
        const HARNESS_SLACK: usize = 4096;
        let output = mesh.primitive.vertex_count() * 16;
        assert!(
            timings[0].peak + HARNESS_SLACK >= output && timings[0].peak <= 2 * output,
            "peak {} for a {output}-byte output",
            timings[0].peak
        );
        #[cfg(target_os = "linux")]
        for t in &timings {
            assert!(t.faults_per_call.is_some_and(|f| f >= 0.0), "{t:?}");
        }
    }

    /// Each counted call's faults are its own: a call touching 16 MiB of fresh memory
    /// faults at least once per 2 MiB (once a page without huge pages), one touching
    /// nothing new next to none; the mean is over the calls.
    #[test]
    #[cfg(target_os = "linux")]
    fn faults_are_counted_per_call() {
        let _serial = crate::alloc::testing::one_at_a_time();
        const BYTES: usize = 16 << 20;
        let mut faults = super::Faults::default();
        let mut kept = faults.count(|| {
            let mut fresh = vec![0u8; BYTES];
            fresh.iter_mut().step_by(4096).for_each(|b| *b = 1);
            fresh
        });
        let after_one = faults.per_call().expect("countable");
        assert!(after_one >= (BYTES >> 21) as f64, "{after_one}");
        faults.count(|| kept.iter_mut().step_by(4096).for_each(|b| *b = 2));
        let mean = faults.per_call().expect("countable");
        assert!(mean <= after_one / 2.0 + 50.0, "{mean} after {after_one}");
        std::hint::black_box(&kept);
    }
}
