//! Records the source commit, when built from a git checkout, as `ALTRUIST_SOURCE_COMMIT`.
//! Outside git (a crate tarball, no git installed) nothing is recorded and the build goes on.

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let text = String::from_utf8(out.stdout).ok()?.trim().to_owned();
    (!text.is_empty()).then_some(text)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if let Some(commit) = git(&["rev-parse", "HEAD"]) {
        println!("cargo:rustc-env=ALTRUIST_SOURCE_COMMIT={commit}");
    }
    // Rebuild when HEAD moves: a new commit, a checkout, a reset.
    let dirs =
        [git(&["rev-parse", "--absolute-git-dir"]), git(&["rev-parse", "--path-format=absolute", "--git-common-dir"])];
    for dir in dirs.into_iter().flatten() {
        for name in ["HEAD", "packed-refs", "refs/heads"] {
            let path = Path::new(&dir).join(name);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
}
