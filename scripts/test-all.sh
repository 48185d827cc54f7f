#!/usr/bin/env bash
# The whole test suite, on a fresh machine too: installs what the tests need (Debian's Chromium and
# ChromeDriver for the browser test), then formatting, lints and every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
  echo "test-all: installing chromium and chromium-driver (for the browser test)"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null
fi

cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked

# Each library crate packages as crates.io would take it. Named together, so that cargo resolves
# each one's altruist dependencies from the ones packaged before it (they are not on the registry).
cargo package --no-verify --allow-dirty --locked --quiet \
  -p altruist-model -p altruist-sim -p altruist-maps -p altruist-render -p altruist-experiments -p altruist-viewer
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked --quiet
