//! `altruist serve` on an address that is not loopback: refused without a token or a host
//! allow-list (one line, exit code 2), before anything is bound.

use assert_cmd::Command;

#[test]
fn a_public_address_without_a_token_is_refused_in_one_line() {
    let out = Command::cargo_bin("altruist")
        .unwrap()
        .args(["serve", "--scenario", "corridor", "--host", "0.0.0.0", "--port", "0"])
        .timeout(std::time::Duration::from_secs(60))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--token") && stderr.contains("--allow-host"), "{stderr}");
    assert!(out.stdout.is_empty(), "nothing served: {}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn a_token_that_cannot_travel_in_a_url_is_refused() {
    let out = Command::cargo_bin("altruist")
        .unwrap()
        .args(["serve", "--scenario", "corridor", "--host", "0.0.0.0", "--port", "0", "--token", "a b"])
        .timeout(std::time::Duration::from_secs(60))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("8 to 128 characters"));
}

/// `altruist serve` checks the command line's memory limit with the command line's message: the
/// same scenario is refused by `serve` and `run` in the same words (exit code 2, one line).
#[test]
fn serve_refuses_what_run_refuses_in_the_same_words() {
    let refusal = |command: &str| {
        let out = Command::cargo_bin("altruist")
            .unwrap()
            .args(["--max-memory", "10K", command, "--scenario", "extractor"])
            .args(if command == "serve" { &["--port", "0"][..] } else { &["--steps", "1"][..] })
            .timeout(std::time::Duration::from_secs(60))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{command}: {out:?}");
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        stderr
    };
    let serve = refusal("serve");
    assert!(
        serve.starts_with("error: the simulation (160 × 100 cells, 50 robots) would take about ")
            && serve.contains("above --max-memory 10 KB"),
        "{serve}"
    );
    assert_eq!(serve, refusal("run"));
}
