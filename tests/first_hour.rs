//! A newcomer's first hour, through the binary (issue 16): each test guards one rough edge that
//! main had — a run lost to a bad output path, exit codes, clap's tips cut off, keys without
//! suggestions, silent long runs, enum spellings, the panic report, the help, completions and
//! the manual.

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

fn altruist() -> Command {
    Command::cargo_bin("altruist").unwrap()
}

/// Runs and returns (exit code, stdout, stderr).
fn run(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let o = altruist().current_dir(dir).args(args).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn unusable_output_paths_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    std::fs::create_dir(dir.path().join("adir")).unwrap();
    let cases: [(&[&str], &str); 6] = [
        (&["run", "--steps", "100000", "--out", "afile"], "error: --out afile: exists and is not a folder"),
        (&["run", "--steps", "100000", "--json", "--out", "afile"], "error: --out afile: exists and is not a folder"),
        (&["run", "--steps", "100000", "--out", "afile/sub"], "error: --out afile/sub: afile is a file, not a folder"),
        (&["run", "--steps", "100000", "--snapshot", "adir"], "error: --snapshot adir: expected a .png file"),
        (&["run", "--steps", "100000", "--charts", "afile"], "error: --charts afile: exists and is not a folder"),
        (
            &["run", "--steps", "100000", "--out", "/proc/altruist-out"],
            "error: --out /proc/altruist-out: cannot write into /proc",
        ),
    ];
    for (args, expected) in cases {
        let (code, stdout, stderr) = run(dir.path(), args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(stdout, "", "{args:?}: nothing ran, nothing printed");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with(expected), "{args:?}:\n got  {stderr}\n want {expected}");
    }
    std::fs::create_dir(dir.path().join("adir.png")).unwrap();
    let (code, _, stderr) = run(dir.path(), &["run", "--steps", "100000", "--snapshot", "adir.png"]);
    assert_eq!((code, stderr.trim_end()), (Some(2), "error: --snapshot adir.png: is a folder, expected a file name"));
    let mut left: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    left.sort();
    assert_eq!(left, ["adir", "adir.png", "afile"], "nothing created, no probe left behind");
}

#[test]
fn experiment_with_an_unusable_out_exits_2_and_says_so_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    let (code, stdout, stderr) = run(dir.path(), &["experiment", "corridor", "--runs", "5", "--out", "afile"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(stdout, "");
    assert_eq!(stderr.trim_end(), "error: --out afile: exists and is not a folder");
}

#[test]
fn a_failure_during_the_work_exits_1_not_2() {
    // The folder is fine, so the run goes ahead; summary.json cannot replace a folder of that name.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("out/summary.json/inside")).unwrap();
    let (code, _, stderr) = run(dir.path(), &["run", "--steps", "5", "--out", "out"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.starts_with("error: ") && stderr.contains("summary.json"), "{stderr}");
}

#[test]
fn clap_errors_keep_their_tips_and_usage() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, stderr) = run(dir.path(), &["serv"]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("unrecognized subcommand 'serv'"), "{stderr}");
    assert!(stderr.contains("tip: some similar subcommands exist: 'scenario', 'serve'"), "{stderr}");
    assert!(stderr.contains("Usage: altruist"), "{stderr}");
    let (code, _, stderr) = run(dir.path(), &["run", "--stpes", "10"]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("tip: a similar argument exists: '--steps'"), "{stderr}");
    let (code, _, stderr) = run(dir.path(), &["run", "--robots", "-3"]);
    assert_eq!(code, Some(2));
    assert!(stderr.starts_with("error: invalid value '-3' for '--robots <ROBOTS>'"), "{stderr}");
}

#[test]
fn an_unknown_set_key_gets_the_nearest_keys() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, stderr) = run(dir.path(), &["run", "--set", "model.k_altruizm=1.5"]);
    assert_eq!(code, Some(2));
    assert_eq!(
        stderr.trim_end(),
        "error: --set `model.k_altruizm=1.5`: unknown parameter `model.k_altruizm`; did you mean `model.k_altruism`?"
    );
    let (code, _, stderr) =
        run(dir.path(), &["experiment", "corridor", "--runs", "2", "--set", "robots.wall_reactoin=reflect"]);
    assert_eq!(code, Some(2));
    assert!(stderr.trim_end().ends_with("did you mean `robots.wall_reaction`?"), "{stderr}");
}

#[test]
fn robots_that_do_not_fit_are_told_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, stderr) = run(dir.path(), &["run", "--robots", "10000"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("room for at most 402 robots"), "{stderr}");
    assert!(stderr.contains("--set world.start.radius=R (about "), "{stderr}");
    assert!(stderr.contains("--scenario extractor-large"), "{stderr}");
}

#[test]
fn help_says_what_the_bare_command_does_and_the_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, _) = run(dir.path(), &["--help"]);
    assert_eq!(code, Some(0));
    assert!(
        stdout.contains("2,000 steps") && stdout.contains("./altruist-out/") && stdout.contains("3.5 MB"),
        "{stdout}"
    );
    assert!(stdout.contains("Exit codes: 0 success; 2 bad input or an unusable output path"), "{stdout}");
    assert!(stdout.contains("-q, --quiet") && stdout.contains("-v, --verbose"), "{stdout}");
    let (_, stdout, _) = run(dir.path(), &["run", "--help"]);
    for flag in ["-s, --scenario", "-n, --steps", "-r, --robots", "-a, --alpha", "-o, --out", "-j, --threads"] {
        assert!(stdout.contains(flag), "{flag}: {stdout}");
    }
}

#[test]
fn quiet_prints_only_what_was_asked_and_verbose_says_what_runs() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) = run(dir.path(), &["run", "-q", "-n", "20", "-o", "o"]);
    assert_eq!((code, stdout.as_str(), stderr.as_str()), (Some(0), "", ""));
    assert!(dir.path().join("o/summary.json").is_file());
    let (_, stdout, _) = run(dir.path(), &["run", "--quiet", "-n", "20", "--json"]);
    let v: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["steps"].as_u64(), Some(20));
    let (code, _, stderr) = run(dir.path(), &["run", "-v", "-s", "corridor", "-n", "20", "-r", "5", "-j", "2"]);
    assert_eq!(code, Some(0));
    assert!(stderr.starts_with("altruist: running `corridor`: 5 robots, 20 steps, seed"), "{stderr}");
    assert!(stderr.contains("on 2 threads"), "{stderr}");
}

#[test]
fn run_threads_gives_the_serial_results_and_zero_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let json = |args: &[&str]| {
        let (code, stdout, stderr) = run(dir.path(), args);
        assert_eq!(code, Some(0), "{stderr}");
        let mut v: Value = serde_json::from_str(&stdout).unwrap();
        let o = v.as_object_mut().unwrap();
        o.remove("timing");
        v
    };
    let serial = json(&["run", "--json", "--steps", "300", "--serial"]);
    assert_eq!(serial, json(&["run", "--json", "--steps", "300", "--threads", "3"]));
    assert_eq!(serial["steps"].as_u64(), Some(300));
    let (code, _, stderr) = run(dir.path(), &["run", "--threads", "0"]);
    assert_eq!((code, stderr.trim_end()), (Some(2), "error: --threads 0: expected at least 1 thread"));
}

#[test]
fn enums_are_spelled_in_text_as_in_toml_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) = run(dir.path(), &["experiment", "corridor", "--runs", "2", "--out", "c"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("wall reaction reflect,"), "{stdout}");
    let (_, shown, _) = run(dir.path(), &["scenario", "show", "corridor"]);
    assert!(shown.contains("wall_reaction = \"reflect\""), "{shown}");
}

#[test]
fn summary_json_ends_with_a_newline() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, stderr) = run(dir.path(), &["run", "--steps", "10", "--out", "d"]);
    assert_eq!(code, Some(0), "{stderr}");
    let text = std::fs::read_to_string(dir.path().join("d/summary.json")).unwrap();
    assert!(text.ends_with("}\n"), "{text:?}");
}

#[test]
fn a_panic_reports_its_location_and_asks_for_a_bug_report() {
    let dir = tempfile::tempdir().unwrap();
    let o = altruist()
        .current_dir(dir.path())
        .env_remove("RUST_BACKTRACE")
        .env("ALTRUIST_TEST_PANIC", "1")
        .arg("scenario")
        .arg("list")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.starts_with("error: internal error at src/main.rs:"), "{stderr}");
    assert!(stderr.contains("a panic asked for by ALTRUIST_TEST_PANIC"), "{stderr}");
    assert!(stderr.contains("This is a bug in altruist: please report it at https://"), "{stderr}");
    assert!(stderr.contains("RUST_BACKTRACE=1"), "{stderr}");
    assert!(!stderr.contains("backtrace:"), "{stderr}");
    let o = altruist()
        .current_dir(dir.path())
        .env("RUST_BACKTRACE", "1")
        .env("ALTRUIST_TEST_PANIC", "1")
        .arg("scenario")
        .arg("list")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("\nbacktrace:\n"), "{stderr}");
    // A frame names the function (qualified from the symbol table; from line tables, as in the
    // test profile, by its own name) and the next line its file.
    let frames: Vec<&str> = stderr.lines().map(str::trim).collect();
    let named = frames.windows(2).any(|w| {
        let function = w[0].split_once(": ").map(|(_, f)| f);
        matches!(function, Some("dispatch" | "altruist::dispatch"))
            && w[1].starts_with("at ")
            && w[1].contains("src/main.rs:")
    });
    assert!(named, "the backtrace names the functions and their files: {stderr}");
}

#[test]
fn completions_for_every_shell_and_a_man_page() {
    let dir = tempfile::tempdir().unwrap();
    for (shell, marker) in [
        ("bash", "_altruist()"),
        ("zsh", "#compdef altruist"),
        ("fish", "complete -c altruist"),
        ("powershell", "Register-ArgumentCompleter"),
    ] {
        let (code, stdout, stderr) = run(dir.path(), &["completions", shell]);
        assert_eq!(code, Some(0), "{shell}: {stderr}");
        assert!(stdout.contains(marker), "{shell}: {stdout}");
        assert!(stdout.contains("experiment") && stdout.contains("--scenario"), "{shell}");
    }
    let (code, stdout, _) = run(dir.path(), &["man"]);
    assert_eq!(code, Some(0));
    assert!(stdout.starts_with(".ie") || stdout.contains(".TH altruist 1"), "{stdout}");
    assert!(stdout.contains("Exit codes"), "{stdout}");
    let (code, _, stderr) = run(dir.path(), &["man", "pages"]);
    assert_eq!(code, Some(0), "{stderr}");
    for page in ["altruist.1", "altruist-run.1", "altruist-experiment.1", "altruist-completions.1"] {
        assert!(dir.path().join("pages").join(page).is_file(), "{page}");
    }
}

/// `script` gives the run a terminal, where the bar must appear once the run has lasted a
/// second; `--quiet` hides it.
#[test]
fn a_long_run_shows_progress_on_a_terminal_unless_quiet() {
    let exe = assert_cmd::cargo::cargo_bin("altruist");
    let command = format!("{} run --scenario extractor-large --robots 2000 --steps 2500", exe.display());
    let terminal = |extra: &str| {
        let o = std::process::Command::new("script")
            .args(["-qec", &format!("{command}{extra}"), "/dev/null"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let shown = terminal("");
    assert!(shown.contains("/2500 steps"), "{shown}");
    assert!(shown.contains("extractor-large ["), "{shown}");
    let quiet = terminal(" --quiet");
    assert!(!quiet.contains("steps ("), "{quiet}");
    assert_eq!(quiet.trim(), "", "{quiet}");
    let piped = altruist()
        .args(["run", "--scenario", "extractor-large", "--robots", "2000", "--steps", "2500"])
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&piped.stderr), "", "no bar when stderr is not a terminal");
}
