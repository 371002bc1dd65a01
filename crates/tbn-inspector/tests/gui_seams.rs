//! The seam doctor in the inspector, driven through egui_kittest by role and label: a
//! snapshot of its window on a real asset, a click on a chain showing the same numbers
//! `tbn_core::seams` gives, the tangents toggle moving the jump live, and every shared
//! asset measured without an error.

mod common;

use common::{harness, settle, snapshot_options};
use egui_kittest::kittest::Queryable;
use tbn_core::seams::scene::{SceneSeamOptions, examine_scene};
use tbn_core::tangent_stage::Generate;
use tbn_inspector::gui::{Loaded, Settings};

fn seams_on() -> Settings {
    Settings {
        seams: true,
        ..Default::default()
    }
}

#[test]
fn snapshot_seam_doctor_on_the_water_bottle() {
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let mut loaded =
        Loaded::from_path(&dir.join("WaterBottle/glTF/WaterBottle.gltf")).expect("loads");
    // The window shows the title, which must not depend on where the shared assets are.
    loaded.title = "WaterBottle.gltf".to_owned();
    let Some(mut h) = harness(loaded, seams_on(), 1100.0, 700.0) else {
        return;
    };
    settle(&mut h);
    h.state_mut().select_seam_chain(1);
    settle(&mut h);
    assert_eq!(h.state().error(), None);
    h.snapshot_options("seam_doctor_water_bottle", &snapshot_options());
}

#[test]
fn clicking_a_chain_shows_its_numbers() {
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let path = dir.join("WaterBottle/glTF/WaterBottle.gltf");
    let Some(mut h) = harness(
        Loaded::from_path(&path).expect("loads"),
        Settings::default(),
        1280.0,
        800.0,
    ) else {
        return;
    };
    settle(&mut h);
    assert!(h.query_by_label("Seam doctor").is_none(), "off by default");
    h.get_by_label("Seam doctor: colour UV seams by their shading jump")
        .click();
    settle(&mut h);
    assert!(
        h.query_by_label("Seam doctor").is_some(),
        "its window opens"
    );
    // The first chain, as tbn_core ranks and measures it on its own.
    let scene = tbn_core::loaders::load(&path).expect("loads");
    let reference = examine_scene(&scene, &SceneSeamOptions::default(), &Generate);
    let report = reference[0].report.as_ref().expect("measured");
    let top = &report.chains[0];
    assert!(top.cause.is_some(), "WaterBottle's first chain is visible");
    h.get_by_label_contains("#1 mesh 0 primitive 0").click();
    settle(&mut h);
    assert_eq!(h.state().selected_chain(), Some(top));
    let numbers = format!(
        "jump max {:.2}° p95 {:.2}° mean {:.2}°",
        top.jump.max_deg, top.jump.p95_deg, top.jump.mean_deg
    );
    assert!(h.query_by_label_contains(&numbers).is_some(), "{numbers}");
    let cause = top.cause.map(|c| c.name()).unwrap_or_default();
    assert!(
        h.query_by_label_contains(&format!("cause: {cause}"))
            .is_some()
    );
    // Closing the window turns the doctor off.
    h.get_by_label("Close window").click();
    settle(&mut h);
    assert!(!h.state().settings().seams);
}

#[test]
fn the_tangents_choice_moves_the_jump_live() {
    // The Avocado's stored tangents suit its map across its mirror seams; MikkTSpace's do
    // not (`tbn seams --method mikktspace` ranks two visible chains there).
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let loaded = Loaded::from_path(&dir.join("Avocado/glTF/Avocado.gltf")).expect("loads");
    let Some(mut h) = harness(loaded, seams_on(), 1280.0, 800.0) else {
        return;
    };
    settle(&mut h);
    assert!(h.query_by_label_contains("0 visible").is_some());
    h.state_mut().settings_mut().seams_method = Some(tbn_core::TangentMethod::MikkTSpace);
    settle(&mut h);
    assert!(h.query_by_label_contains("2 visible").is_some());
    h.state_mut().settings_mut().seams_method = None;
    settle(&mut h);
    assert!(h.query_by_label_contains("0 visible").is_some());
}

#[test]
fn every_shared_asset_is_measured_in_the_inspector() {
    let Some(dir) = tbn_test_assets::dir_or_skip() else {
        return;
    };
    let Some(mut h) = harness(Loaded::builtin(), seams_on(), 1280.0, 800.0) else {
        return;
    };
    settle(&mut h);
    for file in tbn_test_assets::FILES {
        let ctx = h.ctx.clone();
        h.state_mut().open(&dir.join(file), &ctx);
        settle(&mut h);
        assert_eq!(h.state().error(), None, "{file}");
        assert!(h.query_by_label_contains(" chains, ").is_some(), "{file}");
        assert!(h.query_by_label_contains("error").is_none(), "{file}");
    }
}
