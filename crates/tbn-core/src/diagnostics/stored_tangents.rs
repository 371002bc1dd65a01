//! The lint of a primitive's stored tangents: what makes them invalid glTF, and how far
//! they are from the MikkTSpace frames a baker would have used.

use glam::{Vec3, Vec4};

use super::{AngleStats, Elements, Finding, Severity, StoredTangentLint, listed};
use crate::policy;
use crate::tangents::TangentFrames;

/// Lints `tangents` (one per vertex) against `normals` and the triangle list `indices`,
/// and, when given, against MikkTSpace's frames of the same primitive; the findings go to
/// `findings`.
pub(super) fn lint(
    tangents: &[Vec4],
    normals: &[Vec3],
    indices: &[u32],
    mikktspace: Option<&TangentFrames>,
    findings: &mut Vec<Finding>,
) -> StoredTangentLint {
    let mut lint = StoredTangentLint::default();
    let mut bad = Vec::new();
    for (v, t) in tangents.iter().enumerate() {
        if !t.is_finite() {
            lint.non_finite += 1;
            bad.push(v as u32);
            continue;
        }
        if (t.truncate().length() - 1.0).abs() > policy::UNIT_TOLERANCE {
            lint.non_unit += 1;
            bad.push(v as u32);
        }
        if t.w != 1.0 && t.w != -1.0 {
            lint.bad_w += 1;
            bad.push(v as u32);
        }
        if t.w < 0.0 {
            lint.negative_w += 1;
        }
        let dn = t.truncate().normalize_or_zero().dot(normals[v]).abs();
        lint.max_abs_dot_normal = lint.max_abs_dot_normal.max(dn);
        if dn > 0.01 {
            lint.not_orthogonal += 1;
        }
    }
    let mixed: Vec<u32> = indices
        .chunks_exact(3)
        .enumerate()
        .filter(|(_, tri)| {
            let w = [tri[0], tri[1], tri[2]].map(|v| tangents[v as usize].w.signum());
            w[0] != w[1] || w[1] != w[2]
        })
        .map(|(t, _)| t as u32)
        .collect();
    lint.mixed_w_triangles = mixed.len();
    lint.vs_mikktspace = mikktspace.map(|m| {
        AngleStats::per_corner(
            indices.len(),
            |c| tangents[indices[c] as usize],
            |c| m.corner(indices, c),
        )
    });
    findings.extend(lint_findings(&lint, bad, mixed));
    lint
}

fn lint_findings(lint: &StoredTangentLint, bad: Vec<u32>, mixed: Vec<u32>) -> Vec<Finding> {
    let mut findings = Vec::new();
    if lint.non_finite + lint.non_unit + lint.bad_w > 0 {
        findings.push(Finding {
            severity: Severity::Error,
            code: "invalid-stored-tangents",
            message: format!(
                "stored tangents: {} non-finite, {} not unit length, {} with w not ±1",
                lint.non_finite, lint.non_unit, lint.bad_w
            ),
            elements: Elements::Vertices(listed(bad)),
        });
    }
    if lint.not_orthogonal > 0 {
        findings.push(Finding {
            severity: Severity::Warning,
            code: "stored-tangents-not-orthogonal",
            message: format!(
                "{} stored tangents are not orthogonal to their normal (max |T·N| = {:.4})",
                lint.not_orthogonal, lint.max_abs_dot_normal
            ),
            elements: Elements::None,
        });
    }
    if !mixed.is_empty() {
        findings.push(Finding {
            severity: Severity::Warning,
            code: "mixed-handedness-triangles",
            message: format!(
                "{} triangles join vertices of opposite w: the bitangent flips inside them",
                mixed.len()
            ),
            elements: Elements::Triangles(listed(mixed)),
        });
    }
    if let Some(s) = lint.vs_mikktspace
        && (s.w_mismatches > 0 || s.max_deg > 0.01)
    {
        findings.push(Finding {
            severity: Severity::Warning,
            code: "stored-tangents-differ-from-mikktspace",
            message: format!(
                "stored tangents differ from MikkTSpace: w on {} of {} corners, angle median \
                 {:.4}°, p99 {:.4}°, max {:.4}° — a map baked with MikkTSpace will show it",
                s.w_mismatches, s.corners, s.median_deg, s.p99_deg, s.max_deg
            ),
            elements: Elements::None,
        });
    }
    findings
}
