#!/usr/bin/env bash
# The whole test suite, on a fresh machine too: installs what the tests need (Debian's Chromium and
# ChromeDriver for the browser tests; Debian's rustc-web and its std sources for the WebAssembly
# module, through scripts/build-web.sh), then formatting, lints and every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
  echo "test-all: installing chromium and chromium-driver (for the browser test)"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null
fi

# The simulator's .wasm, which the static-site test (tests/web_site.rs) serves to Chromium.
bash scripts/build-web.sh --locked

cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked
