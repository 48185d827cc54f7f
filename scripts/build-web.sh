#!/usr/bin/env bash
# Builds the simulator's WebAssembly module for the viewer without a server:
# target/web/altruist_web.wasm (then `altruist web DIR` writes the static site).
#
# The machine's rustup toolchain has no wasm32 standard library and none can be downloaded, so
# this uses Debian's rustc-web with its own std sources (rust-web-src), compiling std for
# wasm32-unknown-unknown with -Zbuild-std (RUSTC_BOOTSTRAP: that flag is unstable). std's own
# dependencies come from crates.io. Installs the packages with apt when missing.
set -euo pipefail
cd "$(dirname "$0")/.."

RUSTC_WEB=/usr/bin/rustc
CARGO_WEB=/usr/bin/cargo
STD_SRC=/usr/lib/rustlib/src/rust/library
# Debian's rustc-web has no rust-lld: the wasm linker of the same LLVM (22).
WASM_LD=/usr/lib/llvm-22/bin/wasm-ld
if ! "$RUSTC_WEB" -V 2>/dev/null | grep -q '^rustc 1\.96' || ! [ -x "$CARGO_WEB" ] || ! [ -d "$STD_SRC/std" ] \
  || ! [ -x "$WASM_LD" ]; then
  echo "build-web: installing Debian's rustc-web, cargo-web, rust-web-src and lld-22 (the wasm32 toolchain)"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
    rustc-web cargo-web rust-web-src lld-22 >/dev/null
fi

start=$(date +%s)
RUSTC="$RUSTC_WEB" RUSTC_BOOTSTRAP=1 CARGO_TARGET_DIR=target/wasm CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_LINKER="$WASM_LD" \
  "$CARGO_WEB" build -p altruist-web --lib --profile web --target wasm32-unknown-unknown \
  -Zbuild-std=std,panic_abort --features libm/unstable-intrinsics "$@"
mkdir -p target/web
cp target/wasm/wasm32-unknown-unknown/web/altruist_web.wasm target/web/altruist_web.wasm
raw=$(stat -c %s target/web/altruist_web.wasm)
gz=$(gzip -9 -c target/web/altruist_web.wasm | wc -c)
echo "build-web: target/web/altruist_web.wasm: $raw bytes, $gz gzip -9, built in $(( $(date +%s) - start )) s"
