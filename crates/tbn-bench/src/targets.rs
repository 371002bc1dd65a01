//! The targets a bench run is held to (issue 11), judged from [`Results`] alone: the same
//! paired speed ratios and memory multiples the README's tables print, compared with the
//! thresholds below. `tbn-bench targets` prints the verdicts and fails when one misses;
//! `tbn-bench run` prints them after its table, and the README shows them.
//!
//! Values are printed with three decimals and judged unrounded, so a ratio of 1.7968 reads
//! 1.797×, never 1.80×, and misses 1.8×.

use std::fmt::Write;

use crate::report::{find, label, speed_ratio};
use crate::{Results, Row};

/// Our MikkTSpace on one thread ÷ meshoptimizer's compatible mode on one thread, at least.
pub const MIKK_OVER_MESHOPT_COMPATIBLE: f64 = 1.5;
/// Our MikkTSpace on two threads ÷ on one, at least.
pub const TWO_THREADS_OVER_ONE: f64 = 1.8;
/// Peak extra memory ÷ the output tangent buffer for our MikkTSpace, at most.
pub const MIKK_PEAK_OVER_OUTPUT: f64 = 3.0;
/// Peak extra memory ÷ the output tangent buffer for seed and Lengyel, at most.
pub const CHEAP_PEAK_OVER_OUTPUT: f64 = 2.0;
/// Every Lengyel weighting ÷ our MikkTSpace, one thread each, at least.
pub const LENGYEL_OVER_MIKK: f64 = 3.0;
/// Seed's speed in million triangles per second, at least (or [`SEED_OVER_FLOOR`]).
pub const SEED_MTRI_PER_S: f64 = 50.0;
/// Seed's time ÷ its memory-bandwidth floor, at most (the alternative to
/// [`SEED_MTRI_PER_S`]).
pub const SEED_OVER_FLOOR: f64 = 2.0;
/// The largest angle to the C MikkTSpace, degrees, on any row of ours.
pub const MAX_ANGLE_TO_REFERENCE_DEG: f32 = 1e-4;
/// How far our MikkTSpace's ns per triangle on the torus may lie from their mean over the
/// sizes (10 K to 4 M triangles), as a fraction of it.
pub const FLATNESS: f64 = 0.30;

/// The methods the memory target for cheap methods covers, by row label.
const CHEAP: [&str; 4] = ["seed", "lengyel-uniform", "lengyel-area", "lengyel-angle"];
/// The Lengyel weightings, by row label.
const LENGYEL: [&str; 3] = ["lengyel-uniform", "lengyel-area", "lengyel-angle"];
/// Our MikkTSpace rows checked against the C reference, by method name.
const OURS_VS_REFERENCE: [&str; 2] = ["mikktspace", "mikktspace-corners"];

/// One target on one mesh (or on all of them): what it asks, what the run measured, and
/// whether it held. A target whose rows are missing from the run (a `--quick` run without
/// ToyCar) did not hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The target, with its threshold.
    pub target: String,
    /// The mesh (`torus 1000000`) or `every mesh`.
    pub scope: String,
    /// What the run measured, or `not measured`.
    pub measured: String,
    /// Whether the target held.
    pub holds: bool,
}

/// The meshes the per-mesh targets are measured on: the largest torus of at most 1.5 M
/// triangles (the 1M-triangle torus of a full run) and ToyCar, where the run has them.
pub fn target_meshes(r: &Results) -> Vec<(&'static str, usize)> {
    let torus = r
        .results
        .iter()
        .filter(|x| x.mesh == "torus")
        .map(|x| x.triangles)
        .filter(|&t| t <= 1_500_000)
        .max();
    let toycar = r
        .results
        .iter()
        .find(|x| x.mesh == "toycar")
        .map(|x| x.triangles);
    [("torus", torus), ("toycar", toycar)]
        .into_iter()
        .filter_map(|(m, t)| t.map(|t| (m, t)))
        .collect()
}

/// The torus sizes the run has, ascending (the scaling rows).
pub fn torus_sizes(r: &Results) -> Vec<usize> {
    let mut sizes: Vec<usize> = r
        .results
        .iter()
        .filter(|x| x.mesh == "torus")
        .map(|x| x.triangles)
        .collect();
    sizes.sort_unstable();
    sizes.dedup();
    sizes
}

/// Peak extra memory ÷ output tangent bytes; `None` where the peak was not counted.
fn peak_over_output(row: &Row) -> Option<f64> {
    row.peak_extra_bytes
        .map(|b| b as f64 / row.output_tangent_bytes.max(1) as f64)
}

/// The verdict from `value`, whether the target held and what was measured (`None`: a
/// row is missing, and the target did not hold).
fn verdict(target: &str, scope: &str, value: Option<(bool, String)>) -> Verdict {
    let (holds, measured) = value.unwrap_or_else(|| (false, "not measured".to_owned()));
    Verdict {
        target: target.to_owned(),
        scope: scope.to_owned(),
        measured,
        holds,
    }
}

/// How many of `verdicts` did not hold.
pub fn missed(verdicts: &[Verdict]) -> usize {
    verdicts.iter().filter(|v| !v.holds).count()
}

/// Every target, in the order of the issue: per mesh, then over every mesh.
pub fn check(r: &Results) -> Vec<Verdict> {
    let mut out = Vec::new();
    let meshes = target_meshes(r);
    if !meshes.iter().any(|(m, _)| *m == "torus") {
        out.push(verdict("the 1M-triangle torus", "torus", None));
    }
    if !meshes.iter().any(|(m, _)| *m == "toycar") {
        out.push(verdict("ToyCar", "toycar", None));
    }
    for (mesh, tris) in meshes {
        let scope = format!("{mesh} {tris}");
        let get = |l: &str| find(r, mesh, tris, l);
        let mikk = get("mikktspace");
        let mikk2 = get("mikktspace 2t");
        let ratio = |a: Option<&Row>, b: Option<&Row>| {
            a.zip(b).map(|(a, b)| {
                let v = speed_ratio(a, b);
                (v, format!("{v:.3}×"))
            })
        };
        out.push(verdict(
            &format!(
                "mikktspace ÷ meshopt-compatible, 1 thread, ≥ {MIKK_OVER_MESHOPT_COMPATIBLE}×"
            ),
            &scope,
            ratio(mikk, get("meshopt-compatible"))
                .map(|(v, shown)| (v >= MIKK_OVER_MESHOPT_COMPATIBLE, shown)),
        ));
        out.push(verdict(
            &format!("mikktspace 2 threads ÷ 1 thread ≥ {TWO_THREADS_OVER_ONE}×"),
            &scope,
            ratio(mikk2, mikk).map(|(v, shown)| (v >= TWO_THREADS_OVER_ONE, shown)),
        ));
        out.push(verdict(
            "mikktspace 2 threads' output bitwise equal to 1 thread's",
            &scope,
            mikk2
                .and_then(|m| m.bitwise_equal_to_one_thread)
                .map(|eq| (eq, if eq { "equal" } else { "differs" }.to_owned())),
        ));
        // The largest multiple among the rows a memory target covers, named.
        let worst_peak = |rows: Vec<Option<&Row>>| {
            let peaks: Option<Vec<(f64, String)>> = rows
                .into_iter()
                .map(|row| row.and_then(|x| peak_over_output(x).map(|p| (p, label(x)))))
                .collect();
            peaks?
                .into_iter()
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(p, l)| (p, format!("{p:.3}× ({l})")))
        };
        out.push(verdict(
            &format!(
                "mikktspace peak extra memory ≤ {MIKK_PEAK_OVER_OUTPUT}× output, 1 and 2 threads"
            ),
            &scope,
            worst_peak(vec![mikk, mikk2]).map(|(v, shown)| (v <= MIKK_PEAK_OVER_OUTPUT, shown)),
        ));
        out.push(verdict(
            &format!("seed and lengyel (f32) peak extra memory ≤ {CHEAP_PEAK_OVER_OUTPUT}× output"),
            &scope,
            worst_peak(CHEAP.iter().map(|l| get(l)).collect())
                .map(|(v, shown)| (v <= CHEAP_PEAK_OVER_OUTPUT, shown)),
        ));
        let slowest_lengyel: Option<Vec<(f64, &str)>> = LENGYEL
            .iter()
            .map(|l| ratio(get(l), mikk).map(|(v, _)| (v, *l)))
            .collect();
        out.push(verdict(
            &format!("every lengyel (f32) ÷ mikktspace ≥ {LENGYEL_OVER_MIKK}×"),
            &scope,
            slowest_lengyel.and_then(|v| {
                v.into_iter()
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(v, l)| {
                        (
                            v >= LENGYEL_OVER_MIKK,
                            format!("{v:.3}× ({l}, the slowest)"),
                        )
                    })
            }),
        ));
        let seed = get("seed");
        // Either half of the target is enough; the value shows both.
        out.push(verdict(
            &format!("seed ≥ {SEED_MTRI_PER_S} Mtri/s, or ≤ {SEED_OVER_FLOOR}× its memory floor"),
            &scope,
            seed.map(|s| {
                let floor = s.bandwidth_floor_ms.map(|f| s.median_ms / f);
                let holds =
                    s.mtri_per_s >= SEED_MTRI_PER_S || floor.is_some_and(|f| f <= SEED_OVER_FLOOR);
                (
                    holds,
                    format!(
                        "{:.1} Mtri/s, {}",
                        s.mtri_per_s,
                        floor.map_or("no floor".into(), |f| format!("{f:.2}× floor"))
                    ),
                )
            }),
        ));
    }
    // Agreement with the C reference on every row of ours that has it.
    let vs: Option<Vec<_>> = r
        .results
        .iter()
        .filter(|x| OURS_VS_REFERENCE.contains(&x.method.name()))
        .map(|x| x.vs_reference)
        .collect();
    out.push(verdict(
        &format!(
            "our mikktspace rows ≤ {MAX_ANGLE_TO_REFERENCE_DEG:e}° and no w mismatch against C"
        ),
        "every mesh",
        vs.filter(|v| !v.is_empty()).map(|v| {
            let angle = v.iter().map(|x| x.angle_deg_max).fold(0.0_f32, f32::max);
            let w = v
                .iter()
                .map(|x| x.w_mismatch_fraction)
                .fold(0.0_f64, f64::max);
            let holds = angle <= MAX_ANGLE_TO_REFERENCE_DEG && w == 0.0;
            (
                holds,
                format!(
                    "max {angle:.1e}°, w mismatch {:.4} % ({} rows)",
                    100.0 * w,
                    v.len()
                ),
            )
        }),
    ));
    // Flat cost per triangle on the torus, at every size the run has.
    let sizes = torus_sizes(r);
    for l in ["mikktspace", "mikktspace 2t"] {
        let ns: Option<Vec<f64>> = sizes
            .iter()
            .map(|&t| find(r, "torus", t, l).map(|x| x.median_ms * 1e6 / t as f64))
            .collect();
        out.push(verdict(
            &format!(
                "{l} ns per triangle within ±{:.0} % of their mean",
                FLATNESS * 100.0
            ),
            "torus, every size",
            ns.filter(|ns| ns.len() >= 2).map(|ns| {
                let mean = ns.iter().sum::<f64>() / ns.len() as f64;
                let dev = ns
                    .iter()
                    .map(|n| (n / mean - 1.0).abs())
                    .fold(0.0, f64::max);
                let shown: Vec<String> = ns.iter().map(|n| format!("{n:.0}")).collect();
                (
                    dev <= FLATNESS,
                    format!("{} (±{:.1} %)", shown.join(" / "), dev * 100.0),
                )
            }),
        ));
    }
    out
}

/// The verdicts as a Markdown table, for the README and the terminal.
pub fn table(verdicts: &[Verdict]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| target | where | this run | holds |");
    let _ = writeln!(s, "|---|---|---:|---|");
    for v in verdicts {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            v.target,
            v.scope,
            v.measured,
            if v.holds { "yes" } else { "**no**" }
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{Verdict, check};
    use crate::Results;
    use serde_json::{Value, json};

    /// A row of `method` on `mesh`, timed `ms` in each of three rounds, with a peak of
    /// `peak` × its 1 000-byte output, and agreeing with C to 1e-5° with no w mismatch.
    fn row(
        mesh: &str,
        tris: usize,
        method: &str,
        threads: usize,
        ms: [f64; 3],
        peak: f64,
    ) -> Value {
        let mut sorted = ms;
        sorted.sort_by(f64::total_cmp);
        json!({
            "mesh": mesh, "triangles": tris, "method": method, "precision": "f32",
            "threads": threads, "runs": 3, "median_ms": sorted[1], "round_ms": ms,
            "mtri_per_s": tris as f64 / sorted[1] / 1e3,
            "peak_extra_bytes": (peak * 1000.0).round() as usize, "output_tangent_bytes": 1000,
            "vs_reference": {"angle_deg_p99": 1e-5, "angle_deg_max": 1e-5, "w_mismatch_fraction": 0.0},
            "bitwise_equal_to_one_thread": if threads > 1 { Some(true) } else { None },
            "bandwidth_floor_ms": 1.0,
        })
    }

    /// The rows of one target mesh, each ratio just on the passing side of its threshold:
    /// mikktspace 10 ms a round, meshopt-compatible 15 (1.5×), 2 threads 5.5 (1.818×),
    /// Lengyel 3.2 (3.125×), seed 2 ms for `tris` triangles.
    fn mesh_rows(mesh: &str, tris: usize) -> Vec<Value> {
        vec![
            row(mesh, tris, "mikktspace", 1, [10.0; 3], 3.0),
            row(mesh, tris, "mikktspace", 2, [5.5; 3], 2.9),
            row(mesh, tris, "meshopt-compatible", 1, [15.0; 3], 12.0),
            row(mesh, tris, "lengyel-uniform", 1, [3.2; 3], 2.0),
            row(mesh, tris, "lengyel-area", 1, [3.2; 3], 1.8),
            row(mesh, tris, "lengyel-angle", 1, [3.2; 3], 1.8),
            row(mesh, tris, "seed", 1, [2.0; 3], 1.0),
        ]
    }

    fn results(rows: Vec<Value>) -> Results {
        serde_json::from_value(json!({
            "machine": {"cpu": "test", "cores": 2, "os": "linux", "date": "2026-12-25"},
            "quick": false,
            "results": rows,
        }))
        .expect("a results file")
    }

    /// Our MikkTSpace on the other torus sizes, at the 1M torus's 10 ns per triangle on one
    /// thread and 5.5 on two.
    fn other_sizes() -> Vec<Value> {
        [10_000usize, 100_000, 4_000_000]
            .into_iter()
            .flat_map(|t| {
                let ms = t as f64 / 1e5;
                [
                    row("torus", t, "mikktspace", 1, [ms; 3], 3.0),
                    row("torus", t, "mikktspace", 2, [0.55 * ms; 3], 2.9),
                ]
            })
            .collect()
    }

    /// Both target meshes (rows 0–6 the torus, 7–13 ToyCar) and the other torus sizes.
    fn passing() -> Vec<Value> {
        let mut rows = mesh_rows("torus", 1_000_000);
        rows.extend(mesh_rows("toycar", 108_936));
        rows.extend(other_sizes());
        rows
    }

    fn misses(v: &[Verdict]) -> Vec<(&str, &str, &str)> {
        v.iter()
            .filter(|v| !v.holds)
            .map(|v| (v.target.as_str(), v.scope.as_str(), v.measured.as_str()))
            .collect()
    }

    /// At the thresholds every target holds: 1.5× exactly, peaks of exactly 3× and 2×,
    /// seed at 500 Mtri/s on the torus and 54.5 on ToyCar, ns per triangle the same at
    /// every torus size.
    #[test]
    fn a_run_at_the_thresholds_meets_every_target() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let v = check(&results(passing()));
        assert_eq!(misses(&v), vec![]);
        assert_eq!(v[16].measured, "6 / 6 / 6 / 6 (±0.0 %)");
        // 7 per mesh, the reference and the two flatness rows.
        assert_eq!(v.len(), 2 * 7 + 3);
        assert_eq!(v[1].measured, "1.818×");
        assert_eq!(v[3].measured, "3.000× (mikktspace)");
    }

    /// Each target misses alone when its row crosses the threshold, and the printed value
    /// is not rounded onto the passing side: 10 ÷ 5.5655 = 1.7968 reads 1.797×.
    #[test]
    fn each_target_misses_alone() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let with = |i: usize, r: Value| {
            let mut rows = passing();
            rows[i] = r;
            misses(&check(&results(rows)))
                .into_iter()
                .map(|(t, s, m)| (t.to_owned(), s.to_owned(), m.to_owned()))
                .collect::<Vec<_>>()
        };
        let one = |t: &str, s: &str, m: &str| vec![(t.to_owned(), s.to_owned(), m.to_owned())];
        assert_eq!(
            with(
                1,
                row("torus", 1_000_000, "mikktspace", 2, [5.5655; 3], 2.9)
            ),
            one(
                "mikktspace 2 threads ÷ 1 thread ≥ 1.8×",
                "torus 1000000",
                "1.797×"
            )
        );
        assert_eq!(
            with(
                9,
                row("toycar", 108_936, "meshopt-compatible", 1, [14.9; 3], 12.0)
            ),
            one(
                "mikktspace ÷ meshopt-compatible, 1 thread, ≥ 1.5×",
                "toycar 108936",
                "1.490×"
            )
        );
        assert_eq!(
            with(0, row("torus", 1_000_000, "mikktspace", 1, [10.0; 3], 3.01)),
            one(
                "mikktspace peak extra memory ≤ 3× output, 1 and 2 threads",
                "torus 1000000",
                "3.010× (mikktspace)"
            )
        );
        assert_eq!(
            with(
                4,
                row("torus", 1_000_000, "lengyel-area", 1, [3.4; 3], 2.01)
            ),
            vec![
                (
                    "seed and lengyel (f32) peak extra memory ≤ 2× output".to_owned(),
                    "torus 1000000".to_owned(),
                    "2.010× (lengyel-area)".to_owned()
                ),
                (
                    "every lengyel (f32) ÷ mikktspace ≥ 3×".to_owned(),
                    "torus 1000000".to_owned(),
                    "2.941× (lengyel-area, the slowest)".to_owned()
                ),
            ]
        );
        // ToyCar's seed at 108 936 triangles in 2.2 ms: 49.5 Mtri/s, 2.2× its floor.
        assert_eq!(
            with(13, row("toycar", 108_936, "seed", 1, [2.2; 3], 1.0)),
            one(
                "seed ≥ 50 Mtri/s, or ≤ 2× its memory floor",
                "toycar 108936",
                "49.5 Mtri/s, 2.20× floor"
            )
        );
        let mut differs = row("toycar", 108_936, "mikktspace", 2, [5.5; 3], 2.9);
        differs["bitwise_equal_to_one_thread"] = json!(false);
        assert_eq!(
            with(8, differs),
            one(
                "mikktspace 2 threads' output bitwise equal to 1 thread's",
                "toycar 108936",
                "differs"
            )
        );
        let mut w = row("toycar", 108_936, "mikktspace", 1, [10.0; 3], 3.0);
        w["vs_reference"]["w_mismatch_fraction"] = json!(1e-6);
        assert_eq!(
            with(7, w),
            one(
                "our mikktspace rows ≤ 1e-4° and no w mismatch against C",
                "every mesh",
                "max 1.0e-5°, w mismatch 0.0001 % (10 rows)"
            )
        );
    }

    /// ns per triangle at 10 K, 100 K, 1 M and 4 M: 83 / 113 / 84 / 105 are within 17.4 %
    /// of their mean 96.25; with 130 at 10 K the mean is 108 and 130 is +20.4 %, 84
    /// −22.2 %, still flat; 140 at 100 K against 83 / 84 / 105 is +35.8 % of 103: a miss.
    #[test]
    fn flatness_is_judged_against_the_mean_of_every_size() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let sized = |ns: [f64; 4]| {
            let mut rows = passing();
            rows.retain(|r| {
                !(r["mesh"] == "torus" && r["method"] == "mikktspace" && r["threads"] == 1)
            });
            for (tris, ns) in [10_000usize, 100_000, 1_000_000, 4_000_000]
                .into_iter()
                .zip(ns)
            {
                let ms = ns * tris as f64 / 1e6;
                rows.push(row("torus", tris, "mikktspace", 1, [ms; 3], 3.0));
            }
            check(&results(rows))
                .into_iter()
                .find(|v| v.target.starts_with("mikktspace ns per triangle"))
                .expect("the flatness verdict")
        };
        let v = sized([83.0, 113.0, 84.0, 105.0]);
        assert!(v.holds);
        assert_eq!(v.measured, "83 / 113 / 84 / 105 (±17.4 %)");
        assert!(sized([130.0, 113.0, 84.0, 105.0]).holds);
        let v = sized([83.0, 140.0, 84.0, 105.0]);
        assert!(!v.holds);
        assert_eq!(v.measured, "83 / 140 / 84 / 105 (±35.9 %)");
    }

    /// A run without ToyCar (or without its 2-thread row) misses the targets it cannot
    /// measure, rather than passing them.
    #[test]
    fn what_a_run_did_not_measure_does_not_hold() {
        let _serial = crate::alloc::testing::one_at_a_time();
        let mut rows = mesh_rows("torus", 1_000_000);
        rows.extend(other_sizes());
        let torus_only = check(&results(rows));
        assert_eq!(
            misses(&torus_only),
            vec![("ToyCar", "toycar", "not measured")]
        );
        let mut rows = passing();
        rows.remove(8);
        let verdicts = check(&results(rows));
        let m = misses(&verdicts);
        // The 2-thread ratio, the bitwise comparison and the 2-thread peak.
        assert_eq!(m.len(), 3, "{m:?}");
        assert!(
            m.iter()
                .all(|(_, s, v)| *s == "toycar 108936" && *v == "not measured")
        );
    }
}
