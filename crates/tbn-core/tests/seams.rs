//! The seam doctor on a mesh whose normal map is baked here, in the test, from analytic
//! fields with MikkTSpace frames: the bake matches MikkTSpace by construction, so with
//! MikkTSpace tangents every seam must be (nearly) invisible, and each thing a test breaks
//! on purpose must show as a jump with that thing named as its cause.
//!
//! The mesh is a curved sheet over [0, 1]² cut into three UV islands: A (x < ½, y < ½),
//! B (x ≥ ½, y < ½, mirrored in u against A) and C (y ≥ ½, turned a quarter against A and
//! squeezed), so that its seams are a mirror line (A|B) and two turned seams (A|C, B|C).

mod common;

use std::collections::BTreeSet;

use common::Rng;
use glam::{Mat3, Vec2, Vec3, Vec4};
use tbn_core::normal_map_convention::GreenGuess;
use tbn_core::seams::{Cause, NormalMap, SeamInput, SeamOptions, SeamReport, measure};
use tbn_core::texel::DecodedTexel;
use tbn_core::{
    FaceWeighting, NormalTexture, Primitive, Sampler, TangentMethod, TangentOptions, TextureRef,
    UvConvention,
};

/// Amplitude of the UV warp, in units of the sheet.
const WARP: f32 = 0.02;
/// Texels a side.
const SIZE: usize = 256;
/// Grid cells along x and along y.
const CELLS: usize = 24;
/// The island squeezed most (C, along x) maps 1 unit of x to 0.45 of the texture.
const SMALLEST_UV_SCALE: f32 = 0.45;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Island {
    A,
    B,
    C,
}

fn island_at(x: f32, y: f32) -> Island {
    if y >= 0.5 {
        Island::C
    } else if x >= 0.5 {
        Island::B
    } else {
        Island::A
    }
}

/// Each island's UV (glTF's top-left origin) of a point (x, y) of the sheet: an affine
/// layout of a wavy warp of (x, y), so that the faces round a vertex have tangents a few
/// degrees apart and the methods' weightings differ.
fn uv_of(island: Island, x: f32, y: f32) -> Vec2 {
    let (x, y) = (x + WARP * (15.0 * y).sin(), y + WARP * (13.0 * x).sin());
    match island {
        Island::A => Vec2::new(0.05 + 0.8 * x, 0.05 + 0.8 * y),
        Island::B => Vec2::new(0.95 - 0.8 * (x - 0.5), 0.05 + 0.8 * y),
        Island::C => Vec2::new(0.05 + 0.8 * (y - 0.5), 0.52 + SMALLEST_UV_SCALE * x),
    }
}

/// The sheet's height and its exact normal.
fn surface(x: f32, y: f32) -> (f32, Vec3) {
    let z = 0.2 * (1.5 * x).sin() * (1.2 * y).cos();
    let zx = 0.3 * (1.5 * x).cos() * (1.2 * y).cos();
    let zy = -0.24 * (1.5 * x).sin() * (1.2 * y).sin();
    (z, Vec3::new(-zx, -zy, 1.0).normalize())
}

/// The shaded normal the map is baked to give: the surface normal tilted by the slope of
/// a height field H = 0.04 sin(12x + 1) sin(10y + 2), so that the map is a gradient (its
/// green convention can be told from its pixels).
fn wanted(x: f32, y: f32) -> Vec3 {
    let hx = 0.48 * (12.0 * x + 1.0).cos() * (10.0 * y + 2.0).sin();
    let hy = 0.40 * (12.0 * x + 1.0).sin() * (10.0 * y + 2.0).cos();
    (surface(x, y).1 + Vec3::new(-hx, -hy, 0.0)).normalize()
}

fn sheet() -> Sheet {
    sheet_of(CELLS)
}

struct Sheet {
    primitive: Primitive,
    island: Vec<Island>,
}

/// The sheet, its triangulation irregular (interior points jittered, diagonals at random),
/// with seam vertices duplicated per island at bit-identical positions.
fn sheet_of(n: usize) -> Sheet {
    let mut rng = Rng::new(14);
    let mut grid = vec![Vec2::ZERO; (n + 1) * (n + 1)];
    for j in 0..=n {
        for i in 0..=n {
            let mut p = Vec2::new(i as f32, j as f32) / n as f32;
            // Jitter off the border and the seam lines (x = ½, y = ½).
            let on_line = |k: usize| k == 0 || k == n || k == n / 2;
            if !on_line(i) && !on_line(j) {
                p += Vec2::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3)) / n as f32;
            }
            grid[j * (n + 1) + i] = p;
        }
    }
    let mut primitive = Primitive::empty(UvConvention::TopLeft);
    primitive.uv_sets.push(Vec::new());
    let mut vertex: std::collections::HashMap<(usize, Island), u32> = Default::default();
    let mut island = Vec::new();
    let mut at = |g: usize, isl: Island, prim: &mut Primitive| -> u32 {
        *vertex.entry((g, isl)).or_insert_with(|| {
            let p = grid[g];
            let (z, normal) = surface(p.x, p.y);
            prim.positions.push(p.extend(z));
            prim.normals.push(normal);
            prim.uv_sets[0].push(uv_of(isl, p.x, p.y));
            (prim.positions.len() - 1) as u32
        })
    };
    for j in 0..n {
        for i in 0..n {
            let c = (Vec2::new(i as f32, j as f32) + 0.5) / n as f32;
            let isl = island_at(c.x, c.y);
            let g = |di: usize, dj: usize| (j + dj) * (n + 1) + i + di;
            let [a, b, cc, d] = [g(0, 0), g(1, 0), g(1, 1), g(0, 1)];
            let tris = if rng.f32() < 0.5 {
                [[a, b, cc], [a, cc, d]]
            } else {
                [[a, b, d], [b, cc, d]]
            };
            for t in tris {
                for v in t {
                    let k = at(v, isl, &mut primitive);
                    primitive.indices.push(k);
                }
                island.push(isl);
            }
        }
    }
    Sheet { primitive, island }
}

/// A vertex's frame as the renderer builds it (`with_frame` in the mesh shader).
fn vertex_frame(normal: Vec3, tangent: Vec4) -> [Vec3; 3] {
    let n = normal.normalize();
    let b_raw = normal.cross(tangent.truncate()) * tangent.w;
    let t = (tangent.truncate() - n * n.dot(tangent.truncate())).normalize();
    let b = (b_raw - n * n.dot(b_raw) - t * t.dot(b_raw)).normalize();
    [t, b, n]
}

/// Bakes the map: every texel within a few texels of a triangle (the nearest triangle by
/// barycentric margin, extrapolated into the padding) stores [`wanted`] in the frame the
/// renderer interpolates there from `frames` (one per corner). `shift` moves island C's
/// content by that many texels along u, without padding.
fn bake(p: &Primitive, island: &[Island], frames: &[Vec4], shift: f32) -> Vec<u8> {
    let mut best = vec![(f32::NEG_INFINITY, usize::MAX, Vec3::ZERO); SIZE * SIZE];
    let uvs = &p.uv_sets[0];
    for (t, &isl) in island.iter().enumerate() {
        let c = [0, 1, 2].map(|k| 3 * t + k);
        let px = c.map(|c| uvs[p.indices[c] as usize] * SIZE as f32);
        let lo = px[0].min(px[1]).min(px[2]) - 4.0;
        let hi = px[0].max(px[1]).max(px[2]) + 4.0;
        let moved = if isl == Island::C { shift } else { 0.0 };
        for ty in lo.y.max(0.0) as usize..(hi.y.ceil() as usize).min(SIZE) {
            for tx in lo.x.max(0.0) as usize..(hi.x.ceil() as usize).min(SIZE) {
                let q = Vec2::new(tx as f32 + 0.5 - moved, ty as f32 + 0.5);
                let area = (px[1] - px[0]).perp_dot(px[2] - px[0]);
                let b1 = (q - px[0]).perp_dot(px[2] - px[0]) / area;
                let b2 = (px[1] - px[0]).perp_dot(q - px[0]) / area;
                let b = Vec3::new(1.0 - b1 - b2, b1, b2);
                let score = b.min_element();
                let slot = &mut best[ty * SIZE + tx];
                if score > -0.6 && score > slot.0 && (moved == 0.0 || score >= 0.0) {
                    *slot = (score, t, b);
                }
            }
        }
    }
    let mut rgba = Vec::with_capacity(SIZE * SIZE * 4);
    for &(_, t, b) in &best {
        let rgb = if t == usize::MAX {
            [128, 128, 255]
        } else {
            let c = [0, 1, 2].map(|k| 3 * t + k);
            let f = c.map(|c| vertex_frame(p.normals[p.indices[c] as usize], frames[c]));
            let lerp = |k: usize| (f[0][k] * b.x + f[1][k] * b.y + f[2][k] * b.z).normalize();
            let m = Mat3::from_cols(lerp(0), lerp(1), lerp(2));
            let at = c.map(|c| p.positions[p.indices[c] as usize]);
            let point = at[0] * b.x + at[1] * b.y + at[2] * b.z;
            DecodedTexel::encode_rgb8(m.inverse() * wanted(point.x, point.y))
        };
        rgba.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
    }
    rgba
}

fn texture() -> NormalTexture {
    NormalTexture {
        texture: TextureRef {
            image: 0,
            tex_coord: 0,
            transform: None,
            sampler: Sampler::default(),
        },
        scale: 1.0,
    }
}

fn mikktspace(p: &Primitive) -> Vec<Vec4> {
    tbn_core::generate_corners(p.view(0))
        .expect("MikkTSpace")
        .tangents
}

fn frames(p: &Primitive, method: TangentMethod) -> Vec<Vec4> {
    let f = tbn_core::generate(p, &TangentOptions::new(method)).expect("generates");
    (0..p.indices.len())
        .map(|c| f.corner(&p.indices, c))
        .collect()
}

fn run(p: &Primitive, frames: &[Vec4], rgba: &[u8], flip_green: bool) -> SeamReport {
    let mut map = NormalMap::new(SIZE as u32, SIZE as u32, rgba, texture()).expect("map");
    map.flip_green = flip_green;
    let input = SeamInput {
        primitive: p,
        uv_set: 0,
        frames,
        map,
    };
    measure(&input, &SeamOptions::default()).expect("measures")
}

/// The islands on either side of each chain, with its p95 jump and cause.
fn by_islands(s: &Sheet, r: &SeamReport) -> Vec<(BTreeSet<Island>, f32, Option<Cause>)> {
    r.chains
        .iter()
        .map(|c| {
            let islands = c
                .triangles()
                .iter()
                .map(|&t| s.island[t as usize])
                .collect();
            (islands, c.jump.p95_deg, c.cause)
        })
        .collect()
}

/// How far a field strays, at most, from the straight blend of its values one texel
/// apart (a texel of the most squeezed island, the warp's stretch included), degrees: what
/// bilinear filtering misses of it.
fn blend_error(field: impl Fn(f32, f32) -> Vec3, texels: f32) -> f32 {
    let step = 1.5 * texels / (SMALLEST_UV_SCALE * SIZE as f32);
    let mut worst = 0.0f32;
    for j in 0..=200 {
        for i in 0..=200 {
            let (x, y) = (i as f32 / 200.0, j as f32 / 200.0);
            for d in [Vec2::new(step, 0.0), Vec2::new(0.0, step)] {
                let ends = field(x, y) + field(x + d.x, y + d.y);
                let mid = field(x + d.x / 2.0, y + d.y / 2.0);
                worst = worst.max(tbn_core::diagnostics::angle_deg(ends, mid));
            }
        }
    }
    worst
}

/// The jump a correct bake may still show: on each side the texel's 8-bit rounding (half a
/// step per channel, √3/255 in [−1, 1] units, the decoded vector at least 0.9 long) and
/// what bilinear filtering misses of the wanted normal and of the surface's frame.
fn bound_deg() -> f32 {
    bound_at(1.0)
}

/// [`bound_deg`] for texels `texels` times as large (a coarser mip level).
fn bound_at(texels: f32) -> f32 {
    let rounding = (3.0f32.sqrt() / 255.0 / 0.9).to_degrees();
    let blur = blend_error(wanted, texels) + blend_error(|x, y| surface(x, y).1, texels);
    2.0 * (rounding + blur)
}

#[test]
fn a_bake_with_mikktspace_frames_shows_no_seam_with_mikktspace_tangents() {
    let s = sheet();
    let mikk = mikktspace(&s.primitive);
    let rgba = bake(&s.primitive, &s.island, &mikk, 0.0);
    let map = NormalMap::new(SIZE as u32, SIZE as u32, &rgba, texture()).expect("map");
    assert_eq!(
        map.green_guess,
        GreenGuess::Up,
        "the bake is a green-up gradient map"
    );
    let r = run(&s.primitive, &mikk, &rgba, false);
    let chains = by_islands(&s, &r);
    let pairs: BTreeSet<Vec<Island>> = chains
        .iter()
        .map(|c| c.0.iter().copied().collect())
        .collect();
    assert_eq!(
        pairs,
        BTreeSet::from([
            vec![Island::A, Island::B],
            vec![Island::A, Island::C],
            vec![Island::B, Island::C],
        ]),
        "{chains:?}"
    );
    assert_eq!(r.unshaded_samples, 0);
    assert!(r.samples > 3 * 80, "{} samples", r.samples);
    let bound = bound_deg();
    for c in &r.chains {
        assert!(
            c.jump.max_deg <= bound,
            "max {} > bound {bound}: {chains:?}",
            c.jump.max_deg
        );
        assert_eq!(c.cause, None);
    }
    assert!(r.visible().next().is_none());
    assert!(r.chains.iter().any(|c| c.mirror), "A|B is a mirror line");
}

#[test]
fn the_assignments_seed_tangents_break_the_seams_and_are_named() {
    let s = sheet();
    let rgba = bake(&s.primitive, &s.island, &mikktspace(&s.primitive), 0.0);
    let seed = frames(&s.primitive, TangentMethod::Seed);
    let r = run(&s.primitive, &seed, &rgba, false);
    let bound = bound_deg();
    for (islands, p95, cause) in by_islands(&s, &r) {
        assert!(p95 > 4.0 * bound, "{islands:?}: {p95}");
        // Seed's w is −1 everywhere: across a mirror line only fresh tangents help; where
        // both sides are wrong alike, negating w (the other V) helps just as well.
        if islands.contains(&Island::A) {
            assert_eq!(cause, Some(Cause::Tangents), "{islands:?}");
        } else {
            assert!(
                matches!(cause, Some(Cause::Tangents | Cause::UvOrigin)),
                "{islands:?} {cause:?}"
            );
        }
    }
}

#[test]
fn uniform_lengyel_tangents_measure_worse_than_mikktspace_and_are_named() {
    // A coarse sheet, whose fans are few and unequal, so that weighting the faces alike
    // moves the frames. Even so uniform Lengyel stays within about a degree of MikkTSpace
    // here, under the 5° of `VISIBLE_JUMP_DEG`: the chains are judged against the bake's
    // own bound instead.
    let s = sheet_of(8);
    let rgba = bake(&s.primitive, &s.island, &mikktspace(&s.primitive), 0.0);
    let lengyel = frames(&s.primitive, TangentMethod::Lengyel(FaceWeighting::Uniform));
    let options = SeamOptions {
        visible_deg: bound_deg() / 2.0,
        ..SeamOptions::default()
    };
    let measured = |frames: &[Vec4]| {
        let map = NormalMap::new(SIZE as u32, SIZE as u32, &rgba, texture()).expect("map");
        let input = SeamInput {
            primitive: &s.primitive,
            uv_set: 0,
            frames,
            map,
        };
        measure(&input, &options).expect("measures")
    };
    let (r, mikk) = (measured(&lengyel), measured(&mikktspace(&s.primitive)));
    let mean = |r: &SeamReport| r.chains.iter().map(|c| c.jump.mean_deg).sum::<f32>();
    assert!(
        mean(&r) > 1.5 * mean(&mikk),
        "{} vs {}",
        mean(&r),
        mean(&mikk)
    );
    assert!(mikk.visible().next().is_none());
    let visible: Vec<_> = r.visible().collect();
    assert!(!visible.is_empty());
    for c in visible {
        assert_eq!(c.cause, Some(Cause::Tangents), "{c:?}");
    }
}

#[test]
fn a_map_read_with_the_wrong_green_shows_on_turned_seams_and_is_named() {
    let s = sheet();
    let mikk = mikktspace(&s.primitive);
    let rgba = bake(&s.primitive, &s.island, &mikk, 0.0);
    let r = run(&s.primitive, &mikk, &rgba, true);
    let bound = bound_deg();
    let chains = by_islands(&s, &r);
    let turned = chains.iter().map(|c| c.1).fold(0.0, f32::max);
    for (islands, p95, cause) in chains {
        // Across A|B (mirrored in u) a wrong green cancels out, T·x − B·y on both sides,
        // but for what the warp bends.
        if islands == BTreeSet::from([Island::A, Island::B]) {
            assert!(p95 <= 0.1 * turned, "{p95} against {turned}");
        } else {
            assert!(p95 > 4.0 * bound, "{islands:?}: {p95}");
            // The map's pixels vote green-up, and it is read green-down.
            assert_eq!(cause, Some(Cause::GreenConvention), "{islands:?}");
        }
    }
}

#[test]
fn tangents_made_for_the_other_v_are_named() {
    let s = sheet();
    let mikk = mikktspace(&s.primitive);
    let rgba = bake(&s.primitive, &s.island, &mikk, 0.0);
    let other_v: Vec<Vec4> = mikk.iter().map(|t| t.with_w(-t.w)).collect();
    let r = run(&s.primitive, &other_v, &rgba, false);
    let visible: Vec<_> = r.visible().collect();
    assert_eq!(
        visible.len(),
        2,
        "the turned seams: {:?}",
        by_islands(&s, &r)
    );
    for c in visible {
        assert_eq!(c.cause, Some(Cause::UvOrigin));
    }
}

#[test]
fn texels_shifted_on_one_side_are_named_as_the_texture() {
    let s = sheet();
    let mikk = mikktspace(&s.primitive);
    let rgba = bake(&s.primitive, &s.island, &mikk, 3.0);
    let r = run(&s.primitive, &mikk, &rgba, false);
    let bound = bound_deg();
    for (islands, p95, cause) in by_islands(&s, &r) {
        if islands.contains(&Island::C) {
            assert!(p95 > 4.0 * bound, "{islands:?}: {p95}");
            assert_eq!(cause, Some(Cause::Texture), "{islands:?}");
        } else {
            assert!(p95 <= bound, "{islands:?}: {p95}");
        }
    }
}

#[test]
fn normals_split_after_the_bake_are_named() {
    let s = sheet();
    let mikk = mikktspace(&s.primitive);
    let rgba = bake(&s.primitive, &s.island, &mikk, 0.0);
    // Island B's normals tilted by 12° about y after baking: a hard edge along A|B and
    // B|C the map was not baked for (the planes stay under the crease angle).
    let mut split = s.primitive.clone();
    let tilt = glam::Quat::from_rotation_y(12f32.to_radians());
    let mut done = vec![false; split.positions.len()];
    for (t, &isl) in s.island.iter().enumerate() {
        for k in 0..3 {
            let v = split.indices[3 * t + k] as usize;
            if isl == Island::B && !done[v] {
                split.normals[v] = tilt * split.normals[v];
                done[v] = true;
            }
        }
    }
    let frames = mikktspace(&split);
    let r = run(&split, &frames, &rgba, false);
    for (islands, p95, cause) in by_islands(&s, &r) {
        if islands.contains(&Island::B) {
            assert!(p95 > 5.0, "{islands:?}: {p95}");
            assert_eq!(cause, Some(Cause::SplitNormals), "{islands:?}");
        }
    }
}

#[test]
fn a_correct_bake_stays_invisible_on_coarser_mip_levels_and_a_shift_fades() {
    let s = sheet();
    let mikk = mikktspace(&s.primitive);
    let at_level = |rgba: &[u8], level: u32| {
        let (w, h, px) =
            tbn_core::texel::normal_mip_rgba8(rgba, SIZE as u32, SIZE as u32, false, level);
        let map = NormalMap::new(w, h, &px, texture()).expect("map");
        let input = SeamInput {
            primitive: &s.primitive,
            uv_set: 0,
            frames: &mikk,
            map,
        };
        measure(&input, &SeamOptions::default()).expect("measures")
    };
    let worst = |r: &SeamReport| r.chains.iter().map(|c| c.jump.max_deg).fold(0.0, f32::max);
    let good = bake(&s.primitive, &s.island, &mikk, 0.0);
    for level in [1, 2] {
        // Each level doubles the texel; the padding of 4 texels covers level 2's filter.
        let bound = bound_at(f32::from(1u8 << level));
        let r = at_level(&good, level);
        assert!(worst(&r) <= bound, "level {level}: {} > {bound}", worst(&r));
    }
    // Texels shifted by 3 (of level 0) are a smaller part of a coarser texel: the jump
    // shrinks level by level.
    let shifted = bake(&s.primitive, &s.island, &mikk, 3.0);
    let jumps: Vec<f32> = (0..3).map(|l| worst(&at_level(&shifted, l))).collect();
    assert!(jumps[0] > jumps[1] && jumps[1] > jumps[2], "{jumps:?}");
}
