//! Why a seam shows: each chain's jump recomputed with one thing changed at a time
//! ([`Cause`] lists the changes), and the change that removes most of it named.

use super::Jump;

/// A change that may remove a seam's jump, and what it means when it does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Cause {
    /// Frames regenerated with MikkTSpace (what bakers use) from the same positions,
    /// normals and UVs: the stored (or generated) tangents differ from the baker's.
    Tangents,
    /// The map read with the other green convention: the map's green convention is wrong.
    GreenConvention,
    /// Every w negated, as tangents made with the other UV origin have it: the tangents
    /// were made for the other V.
    UvOrigin,
    /// Both sides shaded with the mean of their normals (T and B made orthogonal to it):
    /// the normals are split here (a hard edge the map was not baked for).
    SplitNormals,
    /// Side 1's texel replaced by side 0's, carried across the seam by the UV layouts'
    /// rotation or reflection along the edge (what a continuous bake stores there): the
    /// texture itself is discontinuous (missing bake padding, mip bleeding, a shifted
    /// island).
    Texture,
    /// No change removes the jump, and a triangle of the chain has the opposite UV
    /// orientation of all its UV-continuous neighbours (a flipped UV triangle, as `tbn
    /// check` finds them): its map reads from the wrong side, and no frame can agree with
    /// both of its neighbours.
    FlippedUvTriangle,
    /// No single change removes at least half of the jump.
    Unexplained,
}

impl Cause {
    /// The changes tried, in the order ties are broken.
    pub const TRIED: [Cause; 5] = [
        Cause::Tangents,
        Cause::GreenConvention,
        Cause::UvOrigin,
        Cause::SplitNormals,
        Cause::Texture,
    ];

    /// Stable name, e.g. `green-convention`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Cause::Tangents => "tangents",
            Cause::GreenConvention => "green-convention",
            Cause::UvOrigin => "uv-origin",
            Cause::SplitNormals => "split-normals",
            Cause::Texture => "texture",
            Cause::FlippedUvTriangle => "flipped-uv-triangle",
            Cause::Unexplained => "unexplained",
        }
    }

    /// What the cause means, for a user.
    #[must_use]
    pub fn explanation(self) -> &'static str {
        match self {
            Cause::Tangents => "the stored (or generated) tangents differ from the baker's",
            Cause::GreenConvention => "the map's green convention is wrong",
            Cause::UvOrigin => "the tangents were made for the other V",
            Cause::SplitNormals => "the normals are split here (hard edge)",
            Cause::Texture => "the texture itself is discontinuous: bake padding or mip bleeding",
            Cause::FlippedUvTriangle => "a UV triangle here is flipped against its neighbours",
            Cause::Unexplained => "no single change removes it",
        }
    }

    /// What a user can change to see the jump drop (the inspector's toggles).
    #[must_use]
    pub fn remedy(self) -> &'static str {
        match self {
            Cause::Tangents => "regenerate tangents with MikkTSpace (tbn fix)",
            Cause::GreenConvention => "flip the map's green channel",
            Cause::UvOrigin => "generate tangents for the other UV origin",
            Cause::SplitNormals => "bake with the split normals, or smooth them",
            Cause::Texture => "re-bake with more padding",
            Cause::FlippedUvTriangle => "unflip the triangle's UVs, then re-bake",
            Cause::Unexplained => "inspect the texels and frames on both sides",
        }
    }
}

/// The share of a chain's mean jump a change must remove to be named.
pub const REMOVES_AT_LEAST: f32 = 0.5;

/// Names the cause of a jump `baseline` from the jumps with each change
/// (`counterfactuals`, in [`Cause::TRIED`] order). `green_contradicts` says the map's own
/// pixels vote for the other green convention than the one it is read with.
///
/// Flipping green and negating w shade alike (T·x + B·(−y) = T·x + (−B)·y, the two-channel
/// z depending on y² only), so their jumps tie wherever both are tried: the map's pixels
/// decide between them, and without a clear vote against the reading the tangents' V is
/// named.
#[must_use]
pub fn decide(
    baseline: &Jump,
    counterfactuals: &[(Cause, Jump)],
    green_contradicts: bool,
) -> Cause {
    let Some(best) = counterfactuals
        .iter()
        .filter(|(_, j)| j.mean_deg.is_finite())
        .min_by(|a, b| a.1.mean_deg.total_cmp(&b.1.mean_deg))
    else {
        return Cause::Unexplained;
    };
    if best.1.mean_deg > (1.0 - REMOVES_AT_LEAST) * baseline.mean_deg {
        return Cause::Unexplained;
    }
    let tie = |c: Cause| {
        counterfactuals
            .iter()
            .find(|(k, _)| *k == c)
            .is_some_and(|(_, j)| (j.mean_deg - best.1.mean_deg).abs() <= 0.01 * baseline.mean_deg)
    };
    // Green and V tying with the best is the more specific finding, even where
    // regenerating the tangents removes the jump as well (it also fixes their w).
    if tie(Cause::GreenConvention) && tie(Cause::UvOrigin) {
        return if green_contradicts {
            Cause::GreenConvention
        } else {
            Cause::UvOrigin
        };
    }
    // Otherwise the first of the tied changes in the order tried.
    Cause::TRIED.into_iter().find(|&c| tie(c)).unwrap_or(best.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jump(mean_deg: f32) -> Jump {
        Jump {
            max_deg: mean_deg,
            p95_deg: mean_deg,
            mean_deg,
        }
    }

    fn tried(means: [f32; 5]) -> Vec<(Cause, Jump)> {
        Cause::TRIED.into_iter().zip(means.map(jump)).collect()
    }

    #[test]
    fn the_change_that_removes_most_of_the_jump_is_named() {
        let base = jump(20.0);
        assert_eq!(
            decide(&base, &tried([20.0, 18.0, 18.0, 3.0, 19.0]), false),
            Cause::SplitNormals
        );
        assert_eq!(
            decide(&base, &tried([1.0, 18.0, 18.0, 3.0, 19.0]), false),
            Cause::Tangents
        );
        // Removing less than half is not enough.
        assert_eq!(
            decide(&base, &tried([11.0, 18.0, 18.0, 12.0, 19.0]), false),
            Cause::Unexplained
        );
        assert_eq!(decide(&base, &[], false), Cause::Unexplained);
    }

    #[test]
    fn green_and_v_tie_and_the_pixels_decide() {
        let base = jump(20.0);
        let cf = tried([20.0, 2.0, 2.0, 15.0, 19.0]);
        assert_eq!(decide(&base, &cf, true), Cause::GreenConvention);
        assert_eq!(decide(&base, &cf, false), Cause::UvOrigin);
        // MikkTSpace removing it as well as the w flip: still the more specific finding.
        let cf = tried([2.0, 2.0, 2.0, 15.0, 19.0]);
        assert_eq!(decide(&base, &cf, false), Cause::UvOrigin);
        // Where only MikkTSpace and the texture carry tie, the tangents come first.
        let cf = tried([2.0, 12.0, 12.0, 15.0, 2.0]);
        assert_eq!(decide(&base, &cf, false), Cause::Tangents);
    }
}
