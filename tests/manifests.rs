//! The crates can be depended on (issue 16): no `=` pins, versions on the path dependencies, the
//! metadata crates.io asks for, and the workspace lints in every crate. `cargo package` itself runs
//! in scripts/test-all.sh.

use std::path::{Path, PathBuf};

fn manifests() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut all = vec![root.join("Cargo.toml")];
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let path = entry.unwrap().path().join("Cargo.toml");
        if path.is_file() {
            all.push(path);
        }
    }
    all.sort();
    all
}

fn read(path: &Path) -> toml::Table {
    std::fs::read_to_string(path).unwrap().parse().unwrap()
}

/// Every requirement of a dependency table: (name, requirement, has a path).
fn requirements(table: Option<&toml::Value>) -> Vec<(String, Option<String>, bool)> {
    let Some(deps) = table.and_then(toml::Value::as_table) else { return Vec::new() };
    deps.iter()
        .map(|(name, spec)| match spec {
            toml::Value::String(v) => (name.clone(), Some(v.clone()), false),
            other => (
                name.clone(),
                other.get("version").and_then(toml::Value::as_str).map(str::to_owned),
                other.get("path").is_some(),
            ),
        })
        .collect()
}

#[test]
fn no_manifest_pins_a_version_and_path_dependencies_have_versions() {
    let root = read(&manifests()[0]);
    let workspace = root["workspace"]["dependencies"].as_table().unwrap();
    assert!(workspace.contains_key("altruist-sim"));
    let mut tables = vec![("workspace".to_string(), root["workspace"].get("dependencies").cloned())];
    for path in manifests() {
        let m = read(&path);
        for kind in ["dependencies", "dev-dependencies", "build-dependencies"] {
            tables.push((format!("{}: {kind}", path.display()), m.get(kind).cloned()));
        }
    }
    // Crates that are never published (`publish = false`): a path dependency on one carries no
    // version, and `cargo package` drops it (only the tests use them; tests/layering.rs checks
    // they are dev-dependencies only).
    let unpublished: Vec<String> = manifests()
        .iter()
        .map(|p| read(p))
        .filter(|m| m.get("package").and_then(|p| p.get("publish")).and_then(toml::Value::as_bool) == Some(false))
        .filter_map(|m| m["package"]["name"].as_str().map(str::to_owned))
        .collect();
    assert!(unpublished.contains(&"altruist-test-support".to_string()), "{unpublished:?}");
    for (place, table) in tables {
        for (name, requirement, has_path) in requirements(table.as_ref()) {
            if let Some(r) = &requirement {
                assert!(!r.trim_start().starts_with('='), "{place}: {name} = \"{r}\" pins a version");
            }
            if has_path && !unpublished.contains(&name) {
                assert!(requirement.is_some(), "{place}: path dependency {name} without a version");
            }
        }
    }
}

#[test]
fn every_crate_has_its_metadata_a_readme_and_the_workspace_lints() {
    for path in manifests() {
        let m = read(&path);
        let package = m["package"].as_table().unwrap();
        for key in ["description", "license", "repository", "readme"] {
            assert!(package.contains_key(key), "{}: no {key}", path.display());
        }
        let readme = package["readme"].as_str().unwrap();
        assert!(path.parent().unwrap().join(readme).is_file(), "{}: {readme} missing", path.display());
        assert_eq!(
            m.get("lints").and_then(|l| l.get("workspace")).and_then(toml::Value::as_bool),
            Some(true),
            "{}",
            path.display()
        );
    }
    let root = read(&manifests()[0]);
    let lints = &root["workspace"]["lints"];
    assert_eq!(lints["rust"]["unsafe_code"].as_str(), Some("deny"));
    for lib in ["experiments", "maps", "orca", "render", "viewer", "swarm"] {
        let text =
            std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("crates").join(lib).join("src/lib.rs"))
                .unwrap();
        assert!(text.contains("#![forbid(unsafe_code)]"), "{lib}");
    }
    // Every library crate denies `unwrap` outside its tests.
    for lib in ["io", "model", "sim", "maps", "render", "experiments", "viewer", "web", "python", "swarm"] {
        let text =
            std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("crates").join(lib).join("src/lib.rs"))
                .unwrap();
        assert!(text.contains("#![cfg_attr(not(test), deny(clippy::unwrap_used"), "{lib}");
    }
}

#[test]
fn the_release_binary_carries_no_debug_info_and_the_bench_profile_keeps_line_tables() {
    let root = read(&manifests()[0]);
    let profiles = &root["profile"];
    assert_eq!(profiles["release"]["debug"].as_bool(), Some(false));
    assert_eq!(profiles["release"]["strip"].as_str(), Some("debuginfo"));
    assert_eq!(profiles["bench"]["debug"].as_str(), Some("line-tables-only"));
}
