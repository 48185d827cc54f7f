#!/usr/bin/env bash
# The whole test suite, on a fresh machine too: installs what the tests need (Debian's Chromium and
# ChromeDriver for the browser tests; Debian's rustc-web and its std sources for the WebAssembly
# module, through scripts/build-web.sh), then the model crate for a Cortex-M4F with no standard
# library (scripts/build-thumbv7em.sh), then formatting, lints and every test of the workspace (and
# the lane, determinism and golden-run tests again on a build for this CPU), then
# the sweep on a real one-node Slurm cluster (scripts/slurm-test.sh installs and starts it).
set -euo pipefail
cd "$(dirname "$0")/.."

# CI runs on a clean clone, where incremental caches are only written, never read (GBs of disk).
export CARGO_INCREMENTAL=0
# What the disk holds at each stage: the CI machine's free space varies from run to run.
disk() {
  local used
  used=$(du -sh target 2>/dev/null | cut -f1) || used=""
  echo "test-all: $1: ${used:-nothing} in target/, $(df -h --output=avail . | tail -1 | tr -d ' ') free"
}
disk "start"

if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
  echo "test-all: installing chromium and chromium-driver (for the browser test)"
  SUDO=""
  [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium chromium-driver >/dev/null
fi

# The simulator's .wasm, which the static-site test (tests/web_site.rs) serves to Chromium.
bash scripts/build-web.sh --locked
# The model crate with no standard library, for a Cortex-M4F: fails if the model uses std.
bash scripts/build-thumbv7em.sh --locked

# Every package of the lock file, for every target: tests/layering.rs reads `cargo metadata --offline`.
cargo fetch --locked --quiet
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked
disk "after the tests"
# The same bits on the CPU it runs on: the model's and the simulation's lane tests (each against
# its scalar reference), the determinism tests and the golden runs, built for this machine's
# instruction set (`-C target-cpu=native`: AVX2 and FMA on this machine kind, where wide's `f32x8`
# is one AVX register and std's floor one instruction) against files written by baseline builds.
native_features=$(rustc -C target-cpu=native --print cfg | sed -n 's/^target_feature="\(avx[^"]*\|fma\|sse4.1\)"$/\1/p' | tr '\n' ' ')
echo "test-all: lanes, determinism and golden runs on a build for this CPU: ${native_features:-baseline features only}"
native=(env CARGO_TARGET_DIR=target/native RUSTFLAGS="-C target-cpu=native" cargo test --locked --quiet)
"${native[@]}" -p altruist-model --lib
"${native[@]}" -p altruist-sim --lib --test golden --test determinism
disk "after the tests for this CPU"

# Each library crate packages as crates.io would take it. Named together, so that cargo resolves
# each one's altruist dependencies from the ones packaged before it (they are not on the registry).
cargo package --no-verify --allow-dirty --locked --quiet \
  -p altruist-model -p altruist-io -p altruist-sim -p altruist-protocol -p altruist-maps -p altruist-orca -p altruist-render -p altruist-experiments \
  -p altruist-viewer -p altruist-web
# And each one on its own, as `cargo package -p NAME` would: its lock file cannot be resolved while
# its altruist dependencies are not on crates.io, so it is left out (cargo's flag for exactly this).
for crate in altruist-model altruist-io altruist-sim altruist-protocol altruist-maps altruist-orca altruist-render altruist-experiments \
  altruist-viewer altruist-web; do
  cargo package --no-verify --allow-dirty --exclude-lockfile --quiet -p "$crate"
done
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked --quiet
# Python: `import altruist` (crates/python). A virtual environment of its own under target/, the
# wheel built by maturin and installed into it, then pytest (its "no tests collected" exit fails).
echo "test-all: python package"
PY_VENV=target/python-venv
PY_BASE=${ALTRUIST_PYTHON:-python3}
[ -x "$PY_VENV/bin/python" ] || "$PY_BASE" -m venv "$PY_VENV"
"$PY_VENV/bin/python" -m pip install -q --disable-pip-version-check \
  "maturin>=1.9.4,<2" numpy pandas pytest matplotlib nbclient nbformat ipykernel
# The command line and the Rust reference stepper the tests compare with: `cargo test --workspace`
# built both (the binary for the integration tests, the example to check it compiles), so they are
# used as built. `cargo build -p` would resolve other features and compile much of it again.
for built in target/debug/altruist target/debug/examples/reference; do
  [ -x "$built" ] || { echo "test-all: $built was not built by cargo test" >&2; exit 1; }
done
rm -rf target/wheels
"$PY_VENV/bin/maturin" build --release --locked --manifest-path crates/python/Cargo.toml --out target/wheels \
  --interpreter "$PY_VENV/bin/python"
"$PY_VENV/bin/python" -m pip install -q --disable-pip-version-check --force-reinstall --no-deps target/wheels/altruist-*.whl
ALTRUIST_BIN="$PWD/target/debug/altruist" ALTRUIST_REFERENCE="$PWD/target/debug/examples/reference" \
  "$PY_VENV/bin/python" -m pytest -p no:cacheprovider crates/python/tests
disk "after the python package"
# Python again, as a stranger to the code: the `eclipse-zenoh` client from PyPI, in a virtual
# environment of its own, subscribes to a real run of `altruist-swarm` (world + 12 robot processes,
# which `cargo test --workspace` built for crates/swarm/tests) and decodes the signals from the
# schema in docs/DISTRIBUTED.md alone. An install that fails fails the suite.
echo "test-all: python zenoh subscriber"
ZENOH_VENV=target/zenoh-venv
[ -x "$ZENOH_VENV/bin/python" ] || "$PY_BASE" -m venv "$ZENOH_VENV"
"$ZENOH_VENV/bin/python" -m pip install -q --disable-pip-version-check "eclipse-zenoh>=1.10.2,<1.11"
[ -x target/debug/altruist-swarm ] || { echo "test-all: target/debug/altruist-swarm was not built by cargo test" >&2; exit 1; }
ALTRUIST_BIN="$PWD/target/debug/altruist" ALTRUIST_SWARM_BIN="$PWD/target/debug/altruist-swarm" \
  "$ZENOH_VENV/bin/python" crates/swarm/python/test_subscriber.py
disk "after the python zenoh subscriber"
bash scripts/slurm-test.sh target/debug/altruist
disk "end"
