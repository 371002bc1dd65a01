//! Every input the fuzzers ever failed on, kept in `regressions/<target>/` and replayed on
//! stable by `cargo xtask test`: each must now pass its target's checks.

use std::path::Path;

#[test]
fn every_kept_input_passes_its_target() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    let mut replayed = 0;
    for target in tbn_fuzz::TARGETS {
        let run: fn(&[u8]) = match target {
            "gltf" => tbn_fuzz::gltf,
            "obj" => tbn_fuzz::obj,
            "normal_map" => tbn_fuzz::normal_map,
            "tangents" => tbn_fuzz::tangents,
            "fix" => tbn_fuzz::fix,
            other => panic!("no function for target {other}"),
        };
        let dir = root.join(target);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.is_file() && p.file_name().is_some_and(|n| n != ".gitkeep"))
            .collect();
        files.sort();
        for file in files {
            let data = std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            eprintln!("{target}: {}", file.display());
            run(&data);
            replayed += 1;
        }
    }
    eprintln!("{replayed} kept inputs replayed");
}
