//! The node tools of `xtask/node-tools`, run from tests: the Khronos glTF validator and
//! glTF Transform (found through [`crate::node_modules_or_skip`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What the Khronos glTF validator says about one file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Validation {
    /// The file.
    pub file: PathBuf,
    /// Numbers of errors, warnings and infos.
    pub errors: u64,
    /// Warnings.
    pub warnings: u64,
    /// Infos.
    pub infos: u64,
    /// Every message code as `severity:CODE` (0 error, 1 warning, 2 info, 3 hint) with
    /// its count.
    pub codes: BTreeMap<String, u64>,
}

/// The validator's report on each of `files`; `None` after a notice without the node
/// tools. Panics when node or the script fails.
pub fn validate(files: &[&Path]) -> Option<Vec<Validation>> {
    let modules = crate::node_modules_or_skip()?;
    let script = modules.join("../validate.mjs");
    let script = if script.exists() {
        script
    } else {
        PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../xtask/node-tools/validate.mjs"
        ))
    };
    let out = Command::new("node")
        .arg(&script)
        .args(files)
        .env("TBN_NODE_TOOLS", &modules)
        .output()
        .unwrap_or_else(|e| panic!("running node {}: {e}", script.display()));
    assert!(
        out.status.success(),
        "validator: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    Some(
        text.lines()
            .map(|line| {
                let v: serde_json::Value =
                    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
                let n = |k: &str| v[k].as_u64().unwrap_or(u64::MAX);
                Validation {
                    file: PathBuf::from(v["file"].as_str().unwrap_or_default()),
                    errors: n("errors"),
                    warnings: n("warnings"),
                    infos: n("infos"),
                    codes: v["codes"]
                        .as_object()
                        .map(|m| {
                            m.iter()
                                .map(|(k, c)| (k.clone(), c.as_u64().unwrap_or(0)))
                                .collect()
                        })
                        .unwrap_or_default(),
                }
            })
            .collect(),
    )
}

/// `gltf-transform tangents INPUT OUTPUT [--overwrite]` (glTF Transform with the
/// `mikktspace` package); `None` after a notice without the node tools. Panics when it
/// fails.
pub fn gltf_transform_tangents(input: &Path, output: &Path, overwrite: bool) -> Option<()> {
    let tool = crate::node_tool_or_skip("gltf-transform")?;
    let mut c = Command::new(&tool);
    c.arg("tangents").arg(input).arg(output);
    if overwrite {
        c.arg("--overwrite");
    }
    let out = c
        .output()
        .unwrap_or_else(|e| panic!("running {}: {e}", tool.display()));
    assert!(
        out.status.success(),
        "gltf-transform: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(())
}
