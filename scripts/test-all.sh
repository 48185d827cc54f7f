#!/usr/bin/env bash
# The whole test suite, on a fresh machine too: installs what the tests need (Debian's Chromium and
# ChromeDriver for the browser test), then formatting, lints and every test of the workspace, then
# the sweep on a real one-node Slurm cluster (scripts/slurm-test.sh installs and starts it).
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
bash scripts/slurm-test.sh target/debug/altruist
