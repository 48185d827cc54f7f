//! The sim's rooms and their order, read from the `use` lines and paths of `src/` (test modules
//! and comments left out): no module reaches one that reaches it back, and each room reaches only
//! the rooms below it. A reader can then take the crate room by room, from the bottom.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The rooms, bottom first: a room may use only the rooms before it. `fast` sits above `step`:
/// its speed paths are written in the step's terms, which reaches them through `Behaviour::Fast`.
const ROOMS: [&str; 7] = ["seeding", "space", "scenario", "physics", "step", "fast", "behaviours"];

/// `text` without comments and without `#[cfg(test)] mod … { … }` blocks.
fn code_of(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(at) = rest.find("#[cfg(test)]") {
        let after = &rest[at + "#[cfg(test)]".len()..];
        let trimmed = after.trim_start();
        let is_module = trimmed.starts_with("mod ") || trimmed.starts_with("pub(crate) mod ");
        let open = trimmed.find('{');
        match (is_module, open) {
            (true, Some(open)) => {
                out.push_str(&rest[..at]);
                let body = &trimmed[open + 1..];
                let mut depth = 1usize;
                let mut end = body.len();
                for (k, c) in body.char_indices() {
                    match c {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                end = k + 1;
                                break;
                            }
                        }
                        _ => {}
                    }
                }
                rest = &body[end..];
            }
            _ => {
                out.push_str(&rest[..at + "#[cfg(test)]".len()]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The module path of a source file under `src/` (`space/grid.rs` → `space::grid`).
fn module_of(relative: &str) -> String {
    relative.trim_end_matches(".rs").trim_end_matches("/mod").replace('/', "::")
}

/// Every `crate::a::b::…` path in `code`, with the names of `use crate::{a, b::c}` groups.
fn crate_paths(code: &str) -> Vec<Vec<String>> {
    let mut paths = Vec::new();
    for (at, _) in code.match_indices("crate::") {
        let tail = &code[at + "crate::".len()..];
        if let Some(group) = tail.strip_prefix('{') {
            let inner = &group[..group.find('}').unwrap_or(group.len())];
            for part in inner.split(',') {
                let name = part.trim().split(" as ").next().unwrap_or("").trim();
                if !name.is_empty() {
                    paths.push(name.split("::").map(str::to_string).collect());
                }
            }
            continue;
        }
        let end = tail.find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).unwrap_or(tail.len());
        let path: Vec<String> = tail[..end].split("::").filter(|s| !s.is_empty()).map(str::to_string).collect();
        if !path.is_empty() {
            paths.push(path);
        }
    }
    paths
}

/// The modules each module uses, resolving names re-exported at the crate root by `lib.rs`.
fn module_graph(files: &BTreeMap<String, String>) -> BTreeMap<String, BTreeSet<String>> {
    let modules: BTreeSet<String> = files.keys().filter(|m| m.as_str() != "lib").cloned().collect();
    let mut root_names = BTreeMap::new();
    if let Some(lib) = files.get("lib") {
        let lib = code_of(lib);
        for statement in lib.split(';') {
            let statement = statement.trim();
            let Some(used) = statement.strip_prefix("pub use ").or_else(|| statement.strip_prefix("pub type ")) else {
                continue;
            };
            // `pub use a::b::{X, Y}` or `pub use a::b::X`; `pub type X<…> = a::b::X<…>`.
            let (names, from) = if let Some((name, target)) = used.rsplit_once('=') {
                let name = name.split('<').next().unwrap_or("").trim().to_string();
                let target = target.split('<').next().unwrap_or("").trim();
                let module = target.rsplit_once("::").map_or("", |(m, _)| m).to_string();
                (vec![name], module)
            } else if let Some((module, group)) = used.split_once("::{") {
                let names = group.trim_end_matches('}').split(',').map(|n| n.trim().to_string()).collect();
                (names, module.to_string())
            } else {
                let (module, name) = used.rsplit_once("::").unwrap_or(("", used));
                (vec![name.to_string()], module.to_string())
            };
            for name in names.into_iter().filter(|n| !n.is_empty()) {
                root_names.insert(name, from.clone());
            }
        }
    }
    let mut graph = BTreeMap::new();
    for module in &modules {
        let code = code_of(&files[module]);
        let mut used = BTreeSet::new();
        // `super::x` names the parent's `x`: the same as `crate::parent::x`.
        let parent = module.rsplit_once("::").map_or("", |(p, _)| p);
        let code_as_crate_paths =
            code.replace("super::", &format!("crate::{parent}::")).replace("crate::::", "crate::");
        for path in crate_paths(&code_as_crate_paths) {
            if path.len() == 1
                && let Some(from) = root_names.get(&path[0])
            {
                used.insert(from.clone());
                continue;
            }
            if let Some(k) = (1..=path.len()).rev().find(|&k| modules.contains(&path[..k].join("::"))) {
                used.insert(path[..k].join("::"));
            }
        }
        used.remove(module);
        graph.insert(module.clone(), used);
    }
    graph
}

/// The strongly connected groups of more than one module: the import circles.
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    let reach = |from: &String| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.clone()];
        while let Some(m) = todo.pop() {
            for n in graph.get(&m).into_iter().flatten() {
                if seen.insert(n.clone()) {
                    todo.push(n.clone());
                }
            }
        }
        seen
    };
    let mut out: Vec<Vec<String>> = Vec::new();
    for m in graph.keys() {
        let from_m = reach(m);
        if !from_m.contains(m) || out.iter().any(|c| c.contains(m)) {
            continue;
        }
        let group: Vec<String> = from_m.iter().filter(|n| reach(n).contains(m)).cloned().collect();
        out.push(group);
    }
    out
}

fn room_of(module: &str) -> &str {
    module.split("::").next().unwrap_or(module)
}

/// Each use of a room at or above the user's own in [`ROOMS`], as `(module, used module)`.
fn upward_uses(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<(String, String)> {
    let rank = |m: &str| ROOMS.iter().position(|r| *r == room_of(m));
    let mut out = Vec::new();
    for (m, used) in graph {
        for u in used {
            if room_of(m) != room_of(u) && rank(u) >= rank(m) {
                out.push((m.clone(), u.clone()));
            }
        }
    }
    out
}

fn sources() -> BTreeMap<String, String> {
    fn walk(dir: &Path, base: &Path, out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).expect("src/ is readable") {
            let path = entry.expect("an entry").path();
            if path.is_dir() {
                walk(&path, base, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let relative = path.strip_prefix(base).expect("under src").to_string_lossy().replace('\\', "/");
                out.insert(module_of(&relative), std::fs::read_to_string(&path).expect("readable"));
            }
        }
    }
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut out = BTreeMap::new();
    walk(&base, &base, &mut out);
    out
}

#[test]
fn no_module_of_the_sim_reaches_one_that_reaches_it_back() {
    let files = sources();
    let graph = module_graph(&files);
    assert!(graph.len() >= 30, "the sim's modules were read: {:?}", graph.keys());
    assert!(graph["step::sim"].contains("step::behaviour"), "uses are seen: {:?}", graph["step::sim"]);
    assert_eq!(circles(&graph), Vec::<Vec<String>>::new());
}

#[test]
fn each_room_uses_only_the_rooms_below_it() {
    let files = sources();
    let graph = module_graph(&files);
    for module in graph.keys() {
        assert!(ROOMS.contains(&room_of(module)), "{module} is in no room of {ROOMS:?}");
    }
    assert_eq!(upward_uses(&graph), Vec::<(String, String)>::new());
}

#[test]
fn the_check_sees_a_circle_and_an_upward_use() {
    // Three files written here: a circle between two modules of one room, through a root
    // re-export, and a room that uses the one above it.
    let files: BTreeMap<String, String> = [
        ("lib", "pub use space::b::Thing;\npub type Sim<B = X> = step::sim::Sim<B>;"),
        ("space::a", "use crate::Thing;\n// crate::step is only a comment\nfn f() {}"),
        ("space::b", "use super::a;\n#[cfg(test)]\nmod tests { use crate::step::sim; }"),
        ("step::sim", "use crate::{space::a, space::b as c};"),
        ("seeding", "use crate::Sim;"),
    ]
    .into_iter()
    .map(|(m, t)| (m.to_string(), t.to_string()))
    .collect();
    let graph = module_graph(&files);
    assert_eq!(graph["space::a"], BTreeSet::from(["space::b".to_string()]));
    assert_eq!(graph["space::b"], BTreeSet::from(["space::a".to_string()]), "test modules are left out");
    assert_eq!(circles(&graph), vec![vec!["space::a".to_string(), "space::b".to_string()]]);
    assert_eq!(graph["step::sim"], BTreeSet::from(["space::a".to_string(), "space::b".to_string()]));
    assert_eq!(upward_uses(&graph), vec![("seeding".to_string(), "step::sim".to_string())]);
}
