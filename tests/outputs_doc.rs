//! docs/OUTPUTS.md names every column and field the commands write. Each case runs a command and
//! reads one file it wrote; every part of every column or field name (`types[].mean` → `types`,
//! `mean`) must appear in backquotes in the file's section. A new command or file is one more
//! line in `CASES`.

use std::collections::BTreeSet;
use std::path::Path;

use assert_cmd::Command;

#[derive(Clone, Copy)]
enum Format {
    Csv,
    Json,
}

/// (section heading in docs/OUTPUTS.md, arguments, file written into the folder `out`, format).
const CASES: &[(&str, &[&str], &str, Format)] = &[
    ("### run: summary.json", &["run", "--steps", "20", "--out", "out"], "summary.json", Format::Json),
    ("### corridor: runs.csv", &["experiment", "corridor", "--runs", "2", "--out", "out"], "runs.csv", Format::Csv),
    (
        "### corridor: summary.json",
        &["experiment", "corridor", "--runs", "2", "--out", "out"],
        "summary.json",
        Format::Json,
    ),
    ("### deadlock: runs.csv", &["experiment", "deadlock", "--runs", "2", "--out", "out"], "runs.csv", Format::Csv),
    (
        "### deadlock: summary.json",
        &["experiment", "deadlock", "--runs", "2", "--out", "out"],
        "summary.json",
        Format::Json,
    ),
    (
        "### recruitment: runs.csv",
        &["experiment", "recruitment", "--runs", "2", "--out", "out"],
        "runs.csv",
        Format::Csv,
    ),
    (
        "### recruitment: summary.json",
        &["experiment", "recruitment", "--runs", "2", "--out", "out"],
        "summary.json",
        Format::Json,
    ),
    ("### alpha: runs.csv", &["experiment", "alpha", "--runs", "2", "--out", "out"], "runs.csv", Format::Csv),
    ("### alpha: summary.json", &["experiment", "alpha", "--runs", "2", "--out", "out"], "summary.json", Format::Json),
    ("### orca: runs.csv", &["experiment", "orca", "--runs", "2", "--out", "out"], "runs.csv", Format::Csv),
    ("### orca: summary.json", &["experiment", "orca", "--runs", "2", "--out", "out"], "summary.json", Format::Json),
    ("### extractor: runs.csv", &["experiment", "extractor", "--runs", "2", "--out", "out"], "runs.csv", Format::Csv),
    (
        "### extractor: summary.json",
        &["experiment", "extractor", "--runs", "2", "--out", "out"],
        "summary.json",
        Format::Json,
    ),
    ("### network: runs.csv", NETWORK, "runs.csv", Format::Csv),
    ("### network: summary.json", NETWORK, "summary.json", Format::Json),
];

/// A small network grid: two cells, two runs each.
const NETWORK: &[&str] = &[
    "experiment",
    "network",
    "--runs",
    "2",
    "--set",
    "experiment.loss=0,0.5",
    "--set",
    "experiment.delay=0",
    "--set",
    "experiment.extractor_runs=2",
    "--out",
    "out",
];

/// Fields every experiment's summary has, documented once above the sections, and the parts of
/// the recurring nested objects.
const SHARED_SECTION: &str = "## `altruist run` and the main job";

/// The backquoted words of `text`, split at `.` and `[]`.
fn named(text: &str) -> BTreeSet<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .flat_map(|q| q.split(['.', '[', ']', ' ', ',']))
        .filter(|w| !w.is_empty())
        .map(str::to_owned)
        .collect()
}

/// The text of the section under `heading`, to the next heading of the same or a higher level.
fn section<'a>(doc: &'a str, heading: &str) -> &'a str {
    let start = doc.find(&format!("\n{heading}\n")).unwrap_or_else(|| panic!("no section {heading:?}"));
    let body = &doc[start + heading.len() + 2..];
    let level = heading.split(' ').next().unwrap().len();
    let end = body
        .match_indices("\n#")
        .find(|(i, _)| body[i + 1..].chars().take_while(|c| *c == '#').count() <= level)
        .map_or(body.len(), |(i, _)| i);
    &body[..end]
}

/// Every field name of a JSON value, each part of its path. The fields inside `provenance` are
/// checked against its own section (its `scenario` is every scenario key, in SCENARIOS.md).
fn json_names(v: &serde_json::Value, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(map) => {
            for (k, x) in map {
                out.insert(k.clone());
                // `files` is keyed by the names of the files beside it, documented as files.
                if k != "provenance" && k != "files" {
                    json_names(x, out);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter().for_each(|x| json_names(x, out)),
        _ => {}
    }
}

#[test]
fn outputs_md_names_every_column_and_field_written() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/OUTPUTS.md")).unwrap();
    let preamble = &doc[..doc.find(&format!("\n{SHARED_SECTION}\n")).unwrap()];
    let shared = named(preamble);
    for (heading, args, file, format) in CASES {
        let dir = tempfile::tempdir().unwrap();
        let o = Command::cargo_bin("altruist").unwrap().current_dir(dir.path()).arg("-q").args(*args).output().unwrap();
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(dir.path().join("out").join(file)).unwrap();
        let mut written = BTreeSet::new();
        match format {
            Format::Csv => written.extend(text.lines().next().unwrap().split(',').map(str::to_owned)),
            Format::Json => json_names(&serde_json::from_str(&text).unwrap(), &mut written),
        }
        assert!(written.len() >= 5, "{heading}: {written:?}");
        let documented = named(section(&doc, heading));
        let missing: Vec<&String> = written
            .iter()
            .filter(|w| {
                let in_preamble = matches!(format, Format::Json) && shared.contains(*w);
                !(documented.contains(*w) || in_preamble)
            })
            .collect();
        assert!(missing.is_empty(), "docs/OUTPUTS.md, {heading}: undocumented {missing:?}");
        if let (Format::Json, Ok(v)) = (format, serde_json::from_str::<serde_json::Value>(&text))
            && let Some(serde_json::Value::Object(p)) = v.get("provenance")
        {
            let provenance = named(section(&doc, "## Provenance (every `summary.json`)"));
            let missing: Vec<&String> = p.keys().filter(|k| !provenance.contains(*k)).collect();
            assert!(missing.is_empty(), "docs/OUTPUTS.md, provenance: undocumented {missing:?}");
        }
    }
}
