//! The house stays a house: every workspace crate sits on a layer and depends (normal and build
//! dependencies) only on crates of lower layers, and the model, the simulator and the viewer's
//! protocol (which the WebAssembly module builds on) pull in no image, HTTP, async or
//! command-line library, directly or through another crate. Read from
//! `cargo metadata`; a new crate must be given a layer here (and in ARCHITECTURE.md).

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

use serde_json::Value;

/// Each workspace crate's layer: a crate may depend only on crates of a lower layer.
const LAYERS: &[(&str, u32)] = &[
    ("altruist-model", 0),
    ("altruist-io", 0),
    // Test helpers (publish = false), a dev-dependency only: nothing of ours below it.
    ("altruist-test-support", 0),
    ("altruist-sim", 1),
    ("altruist-maps", 2),
    ("altruist-orca", 2),
    ("altruist-protocol", 2),
    ("altruist-render", 3),
    ("altruist-experiments", 3),
    ("altruist-viewer", 4),
    ("altruist-web", 5),
    ("altruist-python", 6),
    ("altruist", 6),
];

/// Libraries the model, the simulator and the protocol must never reach: images, HTTP, async, CLI,
/// terminals.
const FORBIDDEN_BELOW_SIM: &[&str] = &[
    "image",
    "png",
    "gif",
    "tiny-skia",
    "plotters",
    "axum",
    "hyper",
    "tokio",
    "tungstenite",
    "clap",
    "indicatif",
    "anyhow",
    "pyo3",
];

/// The crates that must reach none of [`FORBIDDEN_BELOW_SIM`].
const PLAIN: &[&str] = &["altruist-model", "altruist-sim", "altruist-protocol"];

fn metadata() -> Value {
    let out = Command::new(env!("CARGO"))
        .args(["metadata", "--format-version", "1", "--locked", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// Package id → name, and id → the ids of its normal and build dependencies.
fn graph(meta: &Value) -> (BTreeMap<String, String>, BTreeMap<String, Vec<String>>) {
    let names = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| (p["id"].as_str().unwrap_or_default().to_string(), p["name"].as_str().unwrap_or_default().to_string()))
        .collect();
    let deps = meta["resolve"]["nodes"]
        .as_array()
        .expect("resolve nodes")
        .iter()
        .map(|node| {
            let id = node["id"].as_str().unwrap_or_default().to_string();
            let deps = node["deps"]
                .as_array()
                .map(|deps| {
                    deps.iter()
                        .filter(|d| {
                            d["dep_kinds"].as_array().is_some_and(|kinds| kinds.iter().any(|k| k["kind"] != "dev"))
                        })
                        .filter_map(|d| d["pkg"].as_str().map(str::to_string))
                        .collect()
                })
                .unwrap_or_default();
            (id, deps)
        })
        .collect();
    (names, deps)
}

#[test]
fn every_crate_depends_only_on_lower_layers() {
    let meta = metadata();
    let (names, deps) = graph(&meta);
    let layer: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    let members: Vec<String> = meta["workspace_members"]
        .as_array()
        .expect("members")
        .iter()
        .filter_map(|m| m.as_str().map(str::to_string))
        .collect();
    let mut problems = Vec::new();
    for id in &members {
        let name = &names[id];
        let Some(&own) = layer.get(name.as_str()) else {
            problems.push(format!("{name} has no layer: add it to tests/layering.rs and ARCHITECTURE.md"));
            continue;
        };
        for dep in &deps[id] {
            let dep_name = &names[dep];
            if let Some(&theirs) = layer.get(dep_name.as_str())
                && theirs >= own
            {
                problems.push(format!("{name} (layer {own}) depends on {dep_name} (layer {theirs})"));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn model_sim_and_protocol_reach_no_image_http_async_or_cli_library() {
    let meta = metadata();
    let (names, deps) = graph(&meta);
    for root in PLAIN {
        let start = names.iter().find(|(_, n)| n == root).map(|(id, _)| id.clone()).expect("in the workspace");
        let mut seen = BTreeSet::new();
        let mut todo = vec![start];
        while let Some(id) = todo.pop() {
            if seen.insert(id.clone()) {
                todo.extend(deps[&id].iter().cloned());
            }
        }
        let reached: Vec<&str> =
            seen.iter().map(|id| names[id].as_str()).filter(|n| FORBIDDEN_BELOW_SIM.contains(n)).collect();
        assert!(reached.is_empty(), "{root} reaches {reached:?}");
    }
}

#[test]
fn the_test_support_is_only_a_dev_dependency() {
    let meta = metadata();
    let (names, deps) = graph(&meta);
    let users: Vec<&str> = deps
        .iter()
        .filter(|(_, ds)| ds.iter().any(|d| names[d] == "altruist-test-support"))
        .map(|(id, _)| names[id].as_str())
        .collect();
    assert!(users.is_empty(), "{users:?} depend on altruist-test-support outside their tests");
    let packages = meta["packages"].as_array().expect("packages");
    let support = packages.iter().find(|p| p["name"] == "altruist-test-support").expect("in the workspace");
    assert_eq!(support["publish"], serde_json::json!([]), "publish = false");
}
