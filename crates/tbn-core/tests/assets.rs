//! Tangent generation on the real third-party assets of `$TBN_ASSETS` (default
//! `../shared/assets` from the repository root); skipped with a notice when absent.

mod common;

use common::assets;

use tbn_core::diagnostics::AngleStats;
use tbn_core::{TangentMethod, TangentOptions};

use tbn_test_assets::FILES;

/// Stored tangents against MikkTSpace generated from the same data, per corner.
fn stored_vs_generated(file: &str, method: TangentMethod) -> Vec<AngleStats> {
    let dir = assets().expect("checked by caller");
    let scene = tbn_core::loaders::load(&dir.join(file)).expect("loads");
    let mut out = Vec::new();
    for (m, p) in scene.primitives() {
        let prim = &p.primitive;
        let Some(stored) = &prim.tangents else {
            continue;
        };
        let f = tbn_core::generate(prim, &TangentOptions::new(method)).expect("generates");
        let s = AngleStats::per_corner(
            prim.indices.len(),
            |c| stored[prim.indices[c] as usize],
            |c| f.corner(&prim.indices, c),
        );
        eprintln!(
            "{file} mesh {m} primitive {}: {method}: w agrees on {}/{} corners, angle median {:.5}° p99 {:.5}° max {:.5}°",
            p.index,
            s.corners - s.w_mismatches,
            s.corners,
            s.median_deg,
            s.p99_deg,
            s.max_deg
        );
        out.push(s);
    }
    out
}

#[test]
fn every_asset_loads_and_every_method_runs() {
    let Some(dir) = assets() else { return };
    let methods = [
        TangentMethod::Seed,
        TangentMethod::Lengyel(tbn_core::FaceWeighting::Angle),
        TangentMethod::MikkTSpace,
        TangentMethod::MikkTSpaceReference,
        TangentMethod::Basis,
    ];
    for file in FILES {
        let scene =
            tbn_core::loaders::load(&dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(!scene.meshes.is_empty(), "{file}");
        for (m, p) in scene.primitives() {
            for method in methods {
                let f = tbn_core::generate(&p.primitive, &TangentOptions::new(method))
                    .unwrap_or_else(|e| panic!("{file} mesh {m}: {method}: {e}"));
                assert!(f.tangents.iter().all(|t| t.is_finite() && t.w.abs() == 1.0));
            }
        }
    }
}

#[test]
fn stored_tangents_match_generated() {
    // Blender-written glTF tangents are MikkTSpace on (u, 1 − v): with our UV convention the
    // generated frames must equal them on every corner's w and within 0.01°.
    if assets().is_none() {
        return;
    }
    for file in [
        "NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf",
        "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
        "AnisotropyStrengthTest/glTF/AnisotropyStrengthTest.gltf",
    ] {
        for method in [
            TangentMethod::MikkTSpace,
            TangentMethod::MikkTSpaceReference,
        ] {
            let stats = stored_vs_generated(file, method);
            assert!(!stats.is_empty(), "{file} has stored tangents");
            for s in stats {
                assert_eq!(s.w_mismatches, 0, "{file} {method}: {s:?}");
                assert!(s.max_deg <= 0.01, "{file} {method}: {s:?}");
            }
        }
    }
}

#[test]
fn raw_gltf_uvs_would_negate_w_everywhere() {
    // The convention pinned from the other side: reading glTF UVs as if v pointed up gives
    // the same T.xyz but the opposite w on every corner.
    let Some(dir) = assets() else { return };
    let scene = tbn_core::loaders::load(
        &dir.join("NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf"),
    )
    .expect("loads");
    let mut prim = scene.meshes[0].primitives[0].primitive.clone();
    assert_eq!(prim.uv_convention, tbn_core::UvConvention::TopLeft);
    prim.uv_convention = tbn_core::UvConvention::BottomLeft;
    let stored = prim.tangents.clone().expect("stored tangents");
    let f = tbn_core::generate(&prim, &TangentOptions::default()).expect("generates");
    let s = AngleStats::per_corner(
        prim.indices.len(),
        |c| stored[prim.indices[c] as usize],
        |c| f.corner(&prim.indices, c),
    );
    assert_eq!(s.w_mismatches, s.corners, "{s:?}");
}

#[test]
fn approximate_writers_are_measured() {
    // glTF Tools for Unity: close to MikkTSpace but not exact. Avocado: one triangle wound
    // against its normals, so 3 corners of 2046 get the other w (99.85 %). WaterBottle: w
    // agrees on every corner, the 80 triangles whose stored w is mixed included: their
    // corners without a MikkTSpace frame carry the w = −1 the C reference writes there
    // (with the basis frame's T, 120 corners disagreed); about 2 % of its corners are far
    // off in angle (the C reference writes T = (1, 0, 0) at those).
    if assets().is_none() {
        return;
    }
    let avocado = stored_vs_generated("Avocado/glTF/Avocado.gltf", TangentMethod::MikkTSpace);
    assert_eq!(avocado[0].corners, 2046);
    assert_eq!(avocado[0].w_mismatches, 3);
    let bottle = stored_vs_generated(
        "WaterBottle/glTF/WaterBottle.gltf",
        TangentMethod::MikkTSpace,
    );
    assert_eq!(bottle[0].corners, 13530);
    assert_eq!(bottle[0].w_mismatches, 0);
    assert!(bottle[0].p99_deg > 10.0);
}

#[test]
fn own_mikktspace_agrees_with_reference_on_assets() {
    let Some(dir) = assets() else { return };
    for file in FILES {
        let scene = tbn_core::loaders::load(&dir.join(file)).expect("loads");
        for (m, p) in scene.primitives() {
            let prim = &p.primitive;
            if prim.uv_sets.is_empty() {
                continue;
            }
            let ours = common::run(prim, TangentMethod::MikkTSpace);
            let reference = common::run(prim, TangentMethod::MikkTSpaceReference);
            let a = common::compare(&prim.indices, &ours, &reference);
            eprintln!("{file} mesh {m}: ours vs reference: {a:?}");
            assert_eq!(a.w_mismatches, 0, "{file} mesh {m}: {a:?}");
            assert!(a.max_angle_deg <= 0.001, "{file} mesh {m}: {a:?}");
        }
    }
}

/// glTF requires green-up normal maps. The shipped maps read green-up with no green-down
/// tile, except two: ToyCar's, whose top-left quarter (four circles and a hexagon pattern) votes
/// green-down so strongly that it outvotes the flames and seats, which read green-up; and WaterBottle's, mostly flat with painted noise, which stays unclear.
/// Measured guesses are printed for the record.
#[test]
fn gltf_normal_maps_read_as_green_up_except_toycar_hexagons() {
    use tbn_core::normal_map_convention::{GreenGuess, examine};
    let Some(dir) = assets() else { return };
    for file in FILES.iter().filter(|f| f.ends_with(".gltf")) {
        let scene = tbn_core::loaders::load(&dir.join(file)).expect("loads");
        let images: std::collections::BTreeSet<usize> = scene
            .materials
            .iter()
            .filter_map(|m| m.normal_texture.map(|n| n.texture.image))
            .collect();
        for i in images {
            let img = scene.images[i].decode().expect("decodes").to_rgba8();
            let h = examine(img.width() as usize, img.height() as usize, img.as_raw())
                .expect("a valid map");
            let (tiles_up, tiles_down) = h.tile_counts();
            eprintln!(
                "{file} image {i}: {:?} (votes up {}, down {}; tiles up {tiles_up}, down {tiles_down}), two-channel {}, mean length {:.3}, z<0 {:.4}",
                h.green, h.votes_up, h.votes_down, h.two_channel, h.mean_length, h.negative_z
            );
            assert!(!h.two_channel, "{file} image {i}");
            if file.starts_with("ToyCar") && i == 0 {
                assert_eq!(h.green, GreenGuess::Down, "{h:?}");
                // Every green-down tile lies in the top-left quarter (the circles and the
                // hexagons, whose last row spills into the tiles at y = 512);
                // the flames and the seats elsewhere read green-up.
                for t in h.tiles.iter().filter(|t| t.green == GreenGuess::Down) {
                    assert!(t.x < 512 && t.y <= 512, "{t:?}");
                }
                assert!(tiles_up > 0);
                assert!(h.mixed());
            } else if file.starts_with("WaterBottle") || file.starts_with("ToyCar") {
                // WaterBottle's: mostly flat with painted noise, which is not a gradient:
                // both readings win scattered tiles and the map stays unclear. ToyCar's
                // fabric weave (image 4) is unclear in every tile.
                let down: Vec<(usize, usize)> = h
                    .tiles
                    .iter()
                    .filter(|t| t.green == GreenGuess::Down)
                    .map(|t| (t.x, t.y))
                    .collect();
                eprintln!("  green-down tiles: {down:?}");
                if file.starts_with("ToyCar") {
                    assert_eq!((tiles_up, tiles_down), (0, 0));
                }
                assert_eq!(h.green, GreenGuess::Unclear, "{h:?}");
                assert!(
                    tiles_up >= tiles_down,
                    "{file}: {tiles_up} up, {tiles_down} down"
                );
            } else {
                assert_eq!(h.green, GreenGuess::Up, "{file} image {i}: {h:?}");
                assert_eq!(tiles_down, 0, "{file} image {i}");
            }
        }
    }
}
