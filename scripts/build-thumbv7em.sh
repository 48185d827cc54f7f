#!/usr/bin/env bash
# Builds the model crate (altruist-model: Algorithm 1, the satisfactions, the signals, the altruism
# vectors) for a Cortex-M4F/M7 microcontroller, thumbv7em-none-eabihf: no operating system, no
# standard library, `core` and `alloc` only. The test command runs it (scripts/test-all.sh), so a
# `std` use in the model fails the suite.
#
# The machine's rustup toolchain has no thumbv7em library and none can be downloaded, so this uses
# Debian's rustc-web with its own library sources (rust-web-src), as scripts/build-web.sh does for
# WebAssembly, compiling core and alloc with -Zbuild-std (RUSTC_BOOTSTRAP: that flag is unstable).
# An rlib needs no linker. Installs the packages with apt when missing. Extra arguments go to cargo.
set -euo pipefail
cd "$(dirname "$0")/.."

RUSTC_WEB=/usr/bin/rustc
CARGO_WEB=/usr/bin/cargo
STD_SRC=/usr/lib/rustlib/src/rust/library
if ! "$RUSTC_WEB" -V 2>/dev/null | grep -q '^rustc 1\.96' || ! [ -x "$CARGO_WEB" ] || ! [ -d "$STD_SRC/core" ]; then
  echo "build-thumbv7em: installing Debian's rustc-web, cargo-web and rust-web-src (core's sources)"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
    rustc-web cargo-web rust-web-src >/dev/null
fi

start=$(date +%s)
RUSTC="$RUSTC_WEB" RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR=target/thumbv7em \
  "$CARGO_WEB" build -p altruist-model --lib --release --target thumbv7em-none-eabihf \
  -Zbuild-std=core,alloc "$@"
rlib=target/thumbv7em/thumbv7em-none-eabihf/release/libaltruist_model.rlib
[ -f "$rlib" ] || { echo "build-thumbv7em: $rlib was not built" >&2; exit 1; }
echo "build-thumbv7em: $rlib: $(stat -c %s "$rlib") bytes, built in $(( $(date +%s) - start )) s"
