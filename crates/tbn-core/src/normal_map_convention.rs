//! Guessing a tangent-space normal map's conventions from its pixels: green up (OpenGL,
//! glTF) or green down (DirectX), region by region, and whether it is a two-channel map
//! whose z must be rebuilt.
//!
//! The green test uses the fact that a normal map baked from a surface is the gradient of
//! a height field, and a gradient has no curl. With the texel decoded to n in [−1, 1]³,
//! the height's slope along the image's columns is gx = −n.x / n.z; along its rows
//! (downwards) it is gr = +n.y / n.z when green points up the image (OpenGL, the glTF
//! convention) and −n.y / n.z when green points down (DirectX). On each 2 × 2 texel cell
//! the mixed derivatives ∂gx/∂r and ∂gr/∂x (both centred on the cell) must be equal under
//! the right reading; a cell where both are clear of 8-bit noise ([`MIN_CHANGE`]) and not a
//! discontinuity ([`MAX_CHANGE`]) votes green-up when they have the same sign and
//! green-down when they differ. Flipping red instead of green flips the vote too, so a
//! "green-down" region may also be a region mirrored in x. The votes are counted for the
//! whole map and per [`TILE`] × [`TILE`] tile, so a map that mixes conventions (e.g. a
//! detail pattern pasted from a DirectX source) shows where.

/// Side of the tiles voted on separately, texels.
pub const TILE: usize = 64;
/// How many times more votes one reading needs than the other to decide.
pub const CLEAR_RATIO: f32 = 2.0;
/// Votes a tile needs before it decides.
pub const MIN_VOTES: u32 = 32;
/// Smallest mixed derivative that votes (8-bit slopes are quantised to about 0.008).
pub const MIN_CHANGE: f32 = 0.02;
/// Largest mixed derivative that votes (beyond it: an edge, a UV island border).
pub const MAX_CHANGE: f32 = 2.0;

/// The guessed direction of the green channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GreenGuess {
    /// +y points up the image: OpenGL, glTF, Blender.
    Up,
    /// +y points down the image: DirectX, Unreal; flip green to read it as glTF.
    Down,
    /// The map (or tile) is too flat or too noisy to tell.
    Unclear,
}

impl GreenGuess {
    fn from_votes(up: u32, down: u32) -> GreenGuess {
        if up + down < MIN_VOTES {
            GreenGuess::Unclear
        } else if down as f32 > CLEAR_RATIO * up as f32 {
            GreenGuess::Down
        } else if up as f32 > CLEAR_RATIO * down as f32 {
            GreenGuess::Up
        } else {
            GreenGuess::Unclear
        }
    }
}

/// The vote of one tile.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileVote {
    /// Left column of the tile, texels.
    pub x: usize,
    /// Top row of the tile, texels.
    pub y: usize,
    /// Cells voting green-up.
    pub up: u32,
    /// Cells voting green-down.
    pub down: u32,
    /// The tile's verdict.
    pub green: GreenGuess,
}

/// What the pixels of a normal map suggest.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalMapHints {
    /// The green convention most of the map's cells vote for.
    pub green: GreenGuess,
    /// Cells voting green-up, over the whole map.
    pub votes_up: u32,
    /// Cells voting green-down.
    pub votes_down: u32,
    /// Every tile, row by row.
    pub tiles: Vec<TileVote>,
    /// The blue channel is constant, not near 1, while red or green vary: a two-channel
    /// (BC5-style) map whose z must be rebuilt from x and y.
    pub two_channel: bool,
    /// Mean length of the decoded vectors before normalisation (1 for a clean map).
    pub mean_length: f32,
    /// Fraction of texels whose decoded z is negative (impossible for a tangent-space map:
    /// an object-space map, a height map or a two-channel map).
    pub negative_z: f32,
}

impl NormalMapHints {
    /// Tiles that decided green-up and green-down.
    pub fn tile_counts(&self) -> (usize, usize) {
        let n = |g| self.tiles.iter().filter(|t| t.green == g).count();
        (n(GreenGuess::Up), n(GreenGuess::Down))
    }

    /// Some tiles decided green-up and others green-down.
    pub fn mixed(&self) -> bool {
        let (up, down) = self.tile_counts();
        up > 0 && down > 0
    }
}

/// Examines an 8-bit RGBA normal map of `width` × `height` texels, rows top to bottom.
///
/// Returns `None` when `rgba` does not hold `width * height` texels or the map is smaller
/// than 2 × 2. Linear data is assumed (normal maps are not sRGB).
#[must_use]
pub fn examine(width: usize, height: usize, rgba: &[u8]) -> Option<NormalMapHints> {
    if width < 2 || height < 2 || rgba.len() != width.checked_mul(height)?.checked_mul(4)? {
        return None;
    }
    // Decoded from [0, 1] to [−1, 1] (linear, not sRGB).
    let decode = |x: usize, y: usize| {
        let p = &rgba[4 * (y * width + x)..];
        crate::texel::DecodedTexel::from_rgb8([p[0], p[1], p[2]])
            .vector()
            .to_array()
    };
    let (mut lengths, mut negative) = (0.0f64, 0usize);
    let (mut blue_min, mut blue_max) = (u8::MAX, u8::MIN);
    let (mut rg_min, mut rg_max) = ([u8::MAX; 2], [u8::MIN; 2]);
    for y in 0..height {
        for x in 0..width {
            let p = &rgba[4 * (y * width + x)..];
            blue_min = blue_min.min(p[2]);
            blue_max = blue_max.max(p[2]);
            for c in 0..2 {
                rg_min[c] = rg_min[c].min(p[c]);
                rg_max[c] = rg_max[c].max(p[c]);
            }
            let n = decode(x, y);
            lengths += f64::from((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt());
            negative += usize::from(n[2] < 0.0);
        }
    }
    // A flat map has a constant blue near 255 too; a two-channel map's blue is a filler
    // (0, 128, …) that no unit tangent-space normal would give.
    let two_channel =
        blue_max - blue_min <= 2 && blue_max < 230 && (0..2).any(|c| rg_max[c] - rg_min[c] > 8);
    // Slopes (gx, gr read green-up) per texel; None where the texel is too steep (z ≤ 0.1).
    let slope = |x: usize, y: usize| -> Option<(f32, f32)> {
        let mut n = decode(x, y);
        if two_channel {
            n[2] = (1.0 - n[0] * n[0] - n[1] * n[1]).max(0.0).sqrt();
        }
        (n[2] > 0.1).then(|| (-n[0] / n[2], n[1] / n[2]))
    };
    let (tiles_x, tiles_y) = (width.div_ceil(TILE), height.div_ceil(TILE));
    let mut votes = vec![(0u32, 0u32); tiles_x * tiles_y];
    for y in 0..height - 1 {
        for x in 0..width - 1 {
            let (Some(s00), Some(s10), Some(s01), Some(s11)) = (
                slope(x, y),
                slope(x + 1, y),
                slope(x, y + 1),
                slope(x + 1, y + 1),
            ) else {
                continue;
            };
            // ∂gx/∂r and ∂gr/∂x on the 2 × 2 cell, both centred on the cell's middle.
            let dgx_dr = 0.5 * ((s01.0 - s00.0) + (s11.0 - s10.0));
            let dgr_dx = 0.5 * ((s10.1 - s00.1) + (s11.1 - s01.1));
            let clear = |d: f32| (MIN_CHANGE..MAX_CHANGE).contains(&d.abs());
            if !(clear(dgx_dr) && clear(dgr_dx)) {
                continue;
            }
            let v = &mut votes[(y / TILE) * tiles_x + x / TILE];
            // Equal under green-up; green-down negates gr and so ∂gr/∂x.
            if (dgx_dr > 0.0) == (dgr_dx > 0.0) {
                v.0 += 1;
            } else {
                v.1 += 1;
            }
        }
    }
    let tiles: Vec<TileVote> = votes
        .iter()
        .enumerate()
        .map(|(k, &(up, down))| TileVote {
            x: (k % tiles_x) * TILE,
            y: (k / tiles_x) * TILE,
            up,
            down,
            green: GreenGuess::from_votes(up, down),
        })
        .collect();
    let votes_up = votes.iter().map(|v| v.0).sum();
    let votes_down = votes.iter().map(|v| v.1).sum();
    let count = (width * height) as f64;
    Some(NormalMapHints {
        green: GreenGuess::from_votes(votes_up, votes_down),
        votes_up,
        votes_down,
        tiles,
        two_channel,
        mean_length: (lengths / count) as f32,
        negative_z: (negative as f64 / count) as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The height h(x, r) = 3·sin(x/5)·cos(r/7) + sin((x + 2r)/9) in texel units, encoded
    /// green-up, green-down where `down(x, r)`, and with blue 0 for a two-channel map.
    fn bumps(w: usize, h: usize, down: impl Fn(usize, usize) -> bool, two: bool) -> Vec<u8> {
        let height =
            |x: f32, r: f32| 3.0 * (x / 5.0).sin() * (r / 7.0).cos() + ((x + 2.0 * r) / 9.0).sin();
        let mut out = Vec::with_capacity(w * h * 4);
        for r in 0..h {
            for x in 0..w {
                let (xf, rf) = (x as f32, r as f32);
                let e = 1e-2;
                let dx = (height(xf + e, rf) - height(xf - e, rf)) / (2.0 * e);
                let dr = (height(xf, rf + e) - height(xf, rf - e)) / (2.0 * e);
                // Up the image is −r: n ∝ (−∂h/∂x, −∂h/∂up, 1) = (−dx, +dr, 1) green up.
                let g = if down(x, r) { -dr } else { dr };
                let n = glam::Vec3::new(-dx, g, 1.0).normalize();
                let enc = |c: f32| ((c * 0.5 + 0.5) * 255.0).round() as u8;
                out.extend([enc(n.x), enc(n.y), if two { 0 } else { enc(n.z) }, 255]);
            }
        }
        out
    }

    #[test]
    fn green_up_and_green_down_are_told_apart() {
        let up = examine(128, 64, &bumps(128, 64, |_, _| false, false)).expect("valid");
        assert_eq!(up.green, GreenGuess::Up, "{up:?}");
        assert!(up.votes_up > 20 * up.votes_down, "{up:?}");
        assert!(!up.two_channel && !up.mixed());
        assert!((up.mean_length - 1.0).abs() < 0.01, "{up:?}");
        let down = examine(128, 64, &bumps(128, 64, |_, _| true, false)).expect("valid");
        assert_eq!(down.green, GreenGuess::Down, "{down:?}");
        // The same cells vote, the other way round.
        assert_eq!(
            (down.votes_up, down.votes_down),
            (up.votes_down, up.votes_up)
        );
    }

    #[test]
    fn a_region_of_the_other_convention_is_located() {
        // The right half (x ≥ 64, whole tiles) is green-down.
        let h = examine(128, 64, &bumps(128, 64, |x, _| x >= 64, false)).expect("valid");
        assert!(h.mixed());
        assert_eq!(h.tiles.len(), 2);
        assert_eq!((h.tiles[0].x, h.tiles[0].green), (0, GreenGuess::Up));
        assert_eq!((h.tiles[1].x, h.tiles[1].green), (64, GreenGuess::Down));
        assert_eq!(h.tile_counts(), (1, 1));
    }

    #[test]
    fn flat_maps_are_unclear_and_not_two_channel() {
        let flat: Vec<u8> = [128, 128, 255, 255].repeat(16 * 16);
        let h = examine(16, 16, &flat).expect("valid");
        assert_eq!(h.green, GreenGuess::Unclear);
        assert_eq!((h.votes_up, h.votes_down), (0, 0));
        assert_eq!(h.negative_z, 0.0);
        assert!(!h.two_channel);
    }

    #[test]
    fn two_channel_maps_are_recognised_and_still_read() {
        let h = examine(128, 64, &bumps(128, 64, |_, _| true, true)).expect("valid");
        assert!(h.two_channel);
        // Blue 0 decodes to z = −1 everywhere.
        assert_eq!(h.negative_z, 1.0);
        // z is rebuilt for the vote, so the convention is still found.
        assert_eq!(h.green, GreenGuess::Down, "{h:?}");
    }

    #[test]
    fn wrong_sizes_are_refused() {
        assert_eq!(examine(4, 4, &[0; 4 * 4 * 4 - 1]), None);
        assert_eq!(examine(1, 8, &[0; 8 * 4]), None);
        assert_eq!(examine(usize::MAX, 2, &[]), None);
    }
}
