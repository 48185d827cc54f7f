//! `altruist verify DIR` and the digests of `sweep merge`, through the binary: a fresh results
//! folder passes; a change of any one byte of any of its files fails; a changed value in a shard
//! makes `merge` exit 2 naming the shard and the row.

use assert_cmd::Command;

fn altruist() -> Command {
    Command::cargo_bin("altruist").unwrap()
}

#[test]
fn a_fresh_folder_passes_and_one_changed_byte_of_any_file_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = altruist().args(["-q", "experiment", "corridor", "--runs", "2", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = altruist().arg("verify").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("3 files match"), "{}", String::from_utf8_lossy(&o.stdout));
    for name in ["runs.csv", "summary.json", "corridor.png"] {
        let path = out.join(name);
        let original = std::fs::read(&path).unwrap();
        let mut changed = original.clone();
        let at = changed.len() / 2;
        changed[at] ^= 1;
        std::fs::write(&path, &changed).unwrap();
        let o = altruist().arg("verify").arg(&out).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains(name), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        std::fs::write(&path, &original).unwrap();
    }
    let empty = tempfile::tempdir().unwrap();
    assert_eq!(altruist().arg("verify").arg(empty.path()).output().unwrap().status.code(), Some(2));
}

#[test]
fn merge_names_the_shard_and_row_of_a_changed_value() {
    let dir = tempfile::tempdir().unwrap();
    for i in 0..2 {
        let o = altruist()
            .args(["-q", "sweep", "--vary", "model.alpha=0,1", "--runs", "2", "--steps", "30", "--shard"])
            .arg(format!("{i}/2"))
            .arg("--out")
            .arg(dir.path().join(format!("s{i}")))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let rows = dir.path().join("s1").join("shard-00001-of-00002.csv");
    let text = std::fs::read_to_string(&rows).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    // One digit of the last value of the second row.
    let last = lines[2].pop().unwrap();
    lines[2].push(if last == '1' { '2' } else { '1' });
    std::fs::write(&rows, lines.join("\n") + "\n").unwrap();
    let o = altruist()
        .args(["sweep", "merge"])
        .arg(dir.path().join("s0"))
        .arg(dir.path().join("s1"))
        .arg("--out")
        .arg(dir.path().join("m"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("shard 1/2") && err.contains("shard-00001-of-00002.csv:3: row 2 (global run 3)"), "{err}");
    assert!(!dir.path().join("m").join("runs.csv").exists());
}
