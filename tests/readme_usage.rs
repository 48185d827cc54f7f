//! The README's usage lines work, in order, on a fresh clone (issue 29): every line of the block
//! marked `<!-- usage: tested by tests/readme_usage.rs … -->` runs as written, in one empty
//! folder that holds only the repository files the lines read (`tests/data/maps/ros/`), with the
//! built binary for `altruist`, and each line's exit status and one of its outputs are checked.
//! A line added to the README without a row here, or a row without its line, fails the test.
//!
//! Two lines cannot run exactly as written here:
//! - `altruist serve --open` runs with `--port 0` added (port 8080 may be taken on the machine,
//!   by another test or another server) and `BROWSER=true` (the browser "opened" is the `true`
//!   command); it must print its address and answer one HTTP request, and is then killed.
//! - `bash scripts/build-web.sh` installs Debian's wasm toolchain with apt and builds the module
//!   (minutes): it runs only with `ALTRUIST_README_BUILD_WEB=1`. Without the module, the next
//!   line, `altruist web site/`, must exit 2 naming that exact command; with it, write the site.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

const README: &str = include_str!("../README.md");
const MARKER: &str = "<!-- usage: tested by tests/readme_usage.rs";
const BUILD_WEB: &str = "bash scripts/build-web.sh";

/// What a line must do besides exiting as expected.
enum Check {
    /// Its stdout contains this.
    Stdout(&'static str),
    /// Its stdout is empty and these files exist.
    Quiet(&'static [&'static str]),
    /// This file exists and contains this.
    File(&'static str, &'static str),
    /// These files exist.
    Files(&'static [&'static str]),
    /// A server: it prints its address and answers one HTTP request.
    Serves,
    /// The wasm build (see the module's text).
    BuildWeb,
    /// `altruist web DIR` after the build line.
    Web,
}

/// The README's lines, in order, with what each must do (exit 0 unless said otherwise).
fn expected() -> Vec<(&'static str, Check)> {
    use Check::*;
    vec![
        ("altruist", Files(&["altruist-out/summary.json", "altruist-out/snapshot.png", "altruist-out/run.gif"])),
        ("altruist run --json", Stdout("\"delivered\":")),
        (
            "altruist run --scenario corridor --seed 3 --steps 500",
            Stdout("scenario `corridor`, 30 robots, α = 0.7, seed 3, 500 steps"),
        ),
        (
            "altruist run --robots 80 --alpha 0.4 --set model.k_altruism=1.5 --set features.repulsion=false",
            Stdout("80 robots, α = 0.4"),
        ),
        ("altruist scenario list", Stdout("extractor")),
        ("altruist scenario show extractor > my.toml", File("my.toml", "name = \"extractor\"")),
        ("altruist run --scenario my.toml --out results/", File("results/summary.json", "\"delivered\"")),
        (
            "altruist run --snapshot s.png --surface z.png --gif run.gif --gif-every 5 --charts charts/",
            Files(&["s.png", "z.png", "run.gif", "charts"]),
        ),
        ("altruist run --map tests/data/maps/ros/depot.yaml", Stdout("scenario `map:depot`")),
        ("altruist map info tests/data/maps/ros/depot.yaml", Stdout("tests/data/maps/ros/depot.yaml")),
        ("altruist experiment corridor --runs 500", Stdout("random ")),
        ("altruist experiment corridor --physics continuous", Stdout("sliding ")),
        (
            "altruist experiment corridor --runs 100 --types random,sliding,altruism-goal,repulsion",
            Stdout("repulsion "),
        ),
        ("altruist experiment alpha --json", Stdout("{\"alphas\":[")),
        ("altruist serve --open", Serves),
        ("altruist run -q -n 500 -o out/", Quiet(&["out/summary.json"])),
        ("altruist completions bash > altruist.bash", File("altruist.bash", "_altruist()")),
        ("altruist man > altruist.1", File("altruist.1", ".TH altruist 1")),
        (BUILD_WEB, BuildWeb),
        ("altruist web site/", Web),
    ]
}

/// The command lines of the marked block: comments and comment-only lines dropped.
fn usage_lines() -> Vec<String> {
    let start = README.find(MARKER).expect("the README marks its usage block");
    let block = &README[start..];
    let open = block.find("```sh\n").expect("a ```sh block after the marker") + "```sh\n".len();
    let close = block[open..].find("```").expect("the block ends") + open;
    block[open..close]
        .lines()
        .map(|line| {
            let command = match line.find(" #") {
                Some(at) => &line[..at],
                None if line.trim_start().starts_with('#') => "",
                None => line,
            };
            command.trim().to_string()
        })
        .filter(|command| !command.is_empty())
        .collect()
}

fn binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_altruist"))
}

/// `line` with the binary for its leading `altruist`.
fn with_binary(line: &str) -> String {
    let rest = line.strip_prefix("altruist").expect("an altruist line");
    format!("'{}'{rest}", binary().display())
}

/// A folder like a fresh clone's root for these lines: the map files they read, nothing else.
fn fresh_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let from = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps/ros");
    let to = dir.path().join("tests/data/maps/ros");
    std::fs::create_dir_all(&to).unwrap();
    for name in ["depot.yaml", "depot.pgm"] {
        std::fs::copy(from.join(name), to.join(name)).unwrap();
    }
    dir
}

fn shell(line: &str, dir: &Path) -> std::process::Output {
    assert_cmd::Command::new("sh")
        .arg("-c")
        .arg(line)
        .current_dir(dir)
        .env("HOME", dir)
        .env("BROWSER", "true")
        .env_remove("ALTRUIST_WEB_WASM")
        .timeout(Duration::from_secs(600))
        .output()
        .unwrap()
}

/// `altruist serve …` with `--port 0`: its address on stdout, one HTTP request answered `200`.
fn serves(line: &str, dir: &Path) -> Result<(), String> {
    let mut args: Vec<&str> = line.split_whitespace().skip(1).collect();
    args.extend(["--port", "0"]);
    let mut child = Command::new(binary())
        .args(&args)
        .current_dir(dir)
        .env("BROWSER", "true")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut first = String::new();
        let _ = BufReader::new(stdout).read_line(&mut first);
        let _ = tx.send(first);
    });
    let result = (|| {
        let first = rx.recv_timeout(Duration::from_secs(60)).map_err(|_| "no address in 60 s".to_string())?;
        let url = first
            .strip_prefix("altruist viewer at ")
            .and_then(|rest| rest.split_whitespace().next())
            .ok_or_else(|| format!("stdout: {first:?}"))?;
        let rest = url.strip_prefix("http://").ok_or_else(|| format!("not an http URL: {url}"))?;
        let (authority, path) = rest.split_at(rest.find('/').unwrap_or(rest.len()));
        let path = if path.is_empty() { "/" } else { path };
        let mut stream = std::net::TcpStream::connect(authority).map_err(|e| format!("{authority}: {e}"))?;
        stream.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
        write!(stream, "GET {path} HTTP/1.1\r\nHost: {authority}\r\nConnection: close\r\n\r\n").unwrap();
        let mut answer = String::new();
        let _ = stream.read_to_string(&mut answer);
        if !answer.starts_with("HTTP/1.1 200") {
            return Err(format!("GET {url}: {}", answer.lines().next().unwrap_or("no answer")));
        }
        if !answer.contains("<html") && !answer.contains("<!doctype") && !answer.contains("<!DOCTYPE") {
            return Err(format!("GET {url}: not a page"));
        }
        Ok(())
    })();
    let _ = child.kill();
    let _ = child.wait();
    result
}

#[test]
fn the_readme_usage_lines_run_in_order_on_a_fresh_clone() {
    let lines = usage_lines();
    let expected = expected();
    let names: Vec<&str> = expected.iter().map(|(line, _)| *line).collect();
    assert_eq!(lines, names, "the README's usage lines and this test's rows differ: update both");

    let dir = fresh_folder();
    let d = dir.path();
    let wasm = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/web/altruist_web.wasm");
    let mut failures = Vec::new();
    let mut previous = "";
    for (line, check) in &expected {
        let outcome: Result<(), String> = match check {
            Check::Serves => serves(line, d),
            Check::BuildWeb => {
                if std::env::var_os("ALTRUIST_README_BUILD_WEB").is_some() {
                    let out = shell(line, Path::new(env!("CARGO_MANIFEST_DIR")));
                    if out.status.success() {
                        Ok(())
                    } else {
                        Err(format!("exit {:?}: {}", out.status.code(), String::from_utf8_lossy(&out.stderr)))
                    }
                } else {
                    eprintln!("not run: `{line}` (apt and a wasm build; set ALTRUIST_README_BUILD_WEB=1 to run it)");
                    Ok(())
                }
            }
            Check::Web => {
                let out = shell(&with_binary(line), d);
                let stderr = String::from_utf8_lossy(&out.stderr);
                if wasm.exists() {
                    match out.status.code() {
                        Some(0) if d.join("site/index.html").exists() => Ok(()),
                        code => Err(format!("the module is built, yet exit {code:?}: {stderr}")),
                    }
                } else if out.status.code() != Some(2) || stderr.trim_end().lines().count() != 1 {
                    Err(format!("without the module: exit {:?}, expected 2 and one line: {stderr}", out.status.code()))
                } else if !stderr.contains(&format!("`{previous}`")) {
                    Err(format!(
                        "without the module, the error does not give the README's line before it, `{previous}`: {stderr}"
                    ))
                } else {
                    eprintln!("`{line}` without the module: exit 2 naming `{previous}`, as the README says");
                    Ok(())
                }
            }
            _ => {
                let out = shell(&with_binary(line), d);
                let stdout = String::from_utf8_lossy(&out.stdout);
                let stderr = String::from_utf8_lossy(&out.stderr);
                if !out.status.success() {
                    Err(format!("exit {:?}: {stderr}", out.status.code()))
                } else {
                    match check {
                        Check::Stdout(text) if !stdout.contains(text) => {
                            Err(format!("no `{text}` in stdout: {stdout}"))
                        }
                        Check::Quiet(_) if !stdout.is_empty() => Err(format!("stdout not empty: {stdout}")),
                        Check::Quiet(files) | Check::Files(files) => match files.iter().find(|f| !d.join(f).exists()) {
                            Some(missing) => Err(format!("{missing} not written")),
                            None => Ok(()),
                        },
                        Check::File(file, text) => match std::fs::read_to_string(d.join(file)) {
                            Ok(body) if body.contains(text) => Ok(()),
                            Ok(_) => Err(format!("{file} lacks `{text}`")),
                            Err(e) => Err(format!("{file}: {e}")),
                        },
                        _ => Ok(()),
                    }
                }
            }
        };
        if let Err(why) = outcome {
            failures.push(format!("`{line}`: {why}"));
        }
        previous = line;
    }
    assert!(failures.is_empty(), "{} README lines failed:\n{}", failures.len(), failures.join("\n"));
}
