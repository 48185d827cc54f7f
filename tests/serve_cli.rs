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
