//! The house stays a house: every workspace crate sits on a layer and depends (normal and build
//! dependencies) only on crates of lower layers, and the model, the simulator and the viewer's
//! protocol (which the WebAssembly module builds on) pull in no image, HTTP, async or
//! command-line library, directly or through another crate. Read from
//! `cargo metadata`; a new crate must be given a layer here (and in ARCHITECTURE.md). The model
//! has no standard library: it asks none of its dependencies for `std`, and the test command builds
//! it for a microcontroller.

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
    // Robots as processes over Zenoh (a library and the `altruist-swarm` binary).
    ("altruist-swarm", 2),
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

/// Zenoh stays in the swarm crate: the viewer serves a live run from a generic source (its
/// `live` module), and the binary, which depends on both, wires the swarm's watcher to it. No
/// other library of ours reaches Zenoh, directly or through another crate.
#[test]
fn only_the_swarm_crate_and_the_binary_reach_zenoh() {
    let meta = metadata();
    let (names, deps) = graph(&meta);
    let mut reaching = Vec::new();
    for (root, _) in LAYERS {
        let Some(start) = names.iter().find(|(_, n)| n == root).map(|(id, _)| id.clone()) else { continue };
        let mut seen = BTreeSet::new();
        let mut todo = vec![start];
        while let Some(id) = todo.pop() {
            if seen.insert(id.clone()) {
                todo.extend(deps[&id].iter().cloned());
            }
        }
        if seen.iter().any(|id| names[id] == "zenoh") {
            reaching.push(*root);
        }
    }
    assert_eq!(reaching, ["altruist-swarm", "altruist"], "the crates that reach zenoh");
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

/// The features `requested` (plus `default` when `with_default`) turn on in `package`, expanded
/// through its `[features]` table (`dep:x` and `x/f` entries name other crates and are left out).
fn enabled_features(package: &Value, requested: &[String], with_default: bool) -> BTreeSet<String> {
    let table = package["features"].as_object().cloned().unwrap_or_default();
    let mut todo: Vec<String> = requested.to_vec();
    if with_default && table.contains_key("default") {
        todo.push("default".to_string());
    }
    let mut on = BTreeSet::new();
    while let Some(f) = todo.pop() {
        if f.contains('/') || f.starts_with("dep:") || !on.insert(f.clone()) {
            continue;
        }
        if let Some(implied) = table.get(&f).and_then(Value::as_array) {
            todo.extend(implied.iter().filter_map(|v| v.as_str().map(str::to_string)));
        }
    }
    on
}

/// The model is `#![no_std]` (scripts/build-thumbv7em.sh builds it for a Cortex-M4F). A dependency
/// declared with its default features (glam's, serde's, thiserror's and wide's include `std`) would
/// still build on this machine, where std exists, and only the microcontroller build would fail:
/// this says which dependency at once.
#[test]
fn the_model_is_no_std_and_asks_no_dependency_for_std() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib = std::fs::read_to_string(root.join("crates/model/src/lib.rs")).expect("model lib.rs");
    assert!(lib.lines().any(|l| l.trim() == "#![no_std]"), "crates/model/src/lib.rs lost #![no_std]");
    let lines: Vec<&str> = lib.lines().map(str::trim).collect();
    for (i, line) in lines.iter().enumerate() {
        if line.starts_with("extern crate std") {
            assert!(i > 0 && lines[i - 1] == "#[cfg(test)]", "the model links std outside its tests: {line}");
        }
    }
    let test_all = std::fs::read_to_string(root.join("scripts/test-all.sh")).expect("scripts/test-all.sh");
    assert!(
        test_all.lines().any(|l| l.trim_start().starts_with("bash scripts/build-thumbv7em.sh")),
        "scripts/test-all.sh no longer builds the model for thumbv7em-none-eabihf"
    );

    let meta = metadata();
    let packages = meta["packages"].as_array().expect("packages");
    let model = packages.iter().find(|p| p["name"] == "altruist-model").expect("in the workspace");
    let node = meta["resolve"]["nodes"]
        .as_array()
        .expect("resolve nodes")
        .iter()
        .find(|n| n["id"] == model["id"])
        .expect("the model resolved");
    let mut problems = Vec::new();
    for dep in model["dependencies"].as_array().expect("dependencies") {
        if !dep["kind"].is_null() {
            continue; // dev- and build-dependencies run on the host
        }
        let name = dep["name"].as_str().expect("name");
        let id = node["deps"]
            .as_array()
            .expect("deps")
            .iter()
            .filter_map(|d| d["pkg"].as_str())
            .find(|id| packages.iter().any(|p| p["id"] == *id && p["name"] == name))
            .unwrap_or_else(|| panic!("{name} is not resolved for the model"));
        let package = packages.iter().find(|p| p["id"] == id).expect("resolved package");
        let requested: Vec<String> = dep["features"]
            .as_array()
            .map(|fs| fs.iter().filter_map(|f| f.as_str().map(str::to_string)).collect())
            .unwrap_or_default();
        let on = enabled_features(package, &requested, dep["uses_default_features"] == true);
        if on.contains("std") {
            problems.push(format!("altruist-model turns on {name}'s `std` feature (features {on:?})"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
