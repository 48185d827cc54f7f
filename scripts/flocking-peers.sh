#!/usr/bin/env bash
# The flocking example against its peers, measured side by side on this machine:
#
#   scripts/flocking-peers.sh KRABMAGA_EXAMPLES ABMFC [RUNS]
#
# KRABMAGA_EXAMPLES is a checkout of github.com/krABMaga/examples (its `flockers/` model is built
# unchanged against krabmaga 0.6.2 from crates.io, with scripts/peers/krabmaga_flockers_main.rs as
# a headless timing main); ABMFC a checkout of github.com/JuliaDynamics/ABMFrameworksComparison (its
# `Flocking/Mesa` model, run on Mesa 3.3 from PyPI in a virtualenv). Everything is built under
# target/peers/. For each workload the peer runs first, then ours, and the peer's figure goes to
# target/peers/peers.txt, which the example reads (`--peers`) to print ratios against figures
# measured in this run. RUNS (default 5) runs per figure; medians; one thread everywhere. Ours runs
# the krABMaga rules (on `Simulation`) three times: the baseline x86-64 build with its batch scan
# forced to SSE2 (`--simd sse2`), the same build choosing at run time (AVX2 where the CPU has it),
# and a build for this CPU (`-C target-cpu=native`, in target/native-release); the Agents.jl rules
# (a loop outside `Simulation`, no run-time choice) twice, on the two builds. Every path gives the
# same flock to the bit (tests/flocking.rs; scripts/test-all.sh checks the native build's golden runs).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 2 ]; then
  echo "usage: scripts/flocking-peers.sh KRABMAGA_EXAMPLES ABMFC [RUNS]" >&2
  exit 2
fi
examples=$(realpath "$1")
abmfc=$(realpath "$2")
runs=${3:-5}
for need in "$examples/flockers/src/model/bird.rs" "$abmfc/Flocking/Mesa/Flocking.py"; do
  [ -f "$need" ] || { echo "flocking-peers: $need not found" >&2; exit 2; }
done
out=target/peers
mkdir -p "$out"

# krABMaga 0.6's flockers: its model, our headless main, its own crate outside this workspace.
rm -rf "$out/flockers"
cp -r "$examples/flockers" "$out/flockers"
sed -i 's/^krabmaga = .*/krabmaga = "=0.6.2"/' "$out/flockers/Cargo.toml"
printf '\n[workspace]\n' >> "$out/flockers/Cargo.toml"
cp scripts/peers/krabmaga_flockers_main.rs "$out/flockers/src/main.rs"
cargo build --release --quiet --manifest-path "$out/flockers/Cargo.toml"
krabmaga="$out/flockers/target/release/flockers"

# Mesa 3.3 in a virtualenv.
if [ ! -x "$out/mesa-venv/bin/python" ]; then
  python3 -m venv "$out/mesa-venv"
  "$out/mesa-venv/bin/pip" install --quiet "mesa==3.3.*"
fi

cargo build --release --quiet --example flocking
CARGO_TARGET_DIR=target/native-release RUSTFLAGS="-C target-cpu=native" \
  cargo build --release --quiet --example flocking
baseline=target/release/examples/flocking
native=target/native-release/release/examples/flocking
# Ours, with the same arguments: the baseline build on SSE2 and dispatched (krABMaga's rules,
# `--simd` given), then the build for this CPU.
ours() {
  if [[ " $* " == *" --rules krabmaga "* ]]; then
    echo "-- ours, built for baseline x86-64, batch scan forced to SSE2"
    "$baseline" "$@" --simd sse2
    echo "-- ours, built for baseline x86-64, batch scan chosen at run time"
    "$baseline" "$@"
  else
    echo "-- ours, built for baseline x86-64"
    "$baseline" "$@"
  fi
  echo "-- ours, built for this CPU"
  "$native" "$@"
}
peers="$out/peers.txt"
: > "$peers"

echo "== Mesa $("$out/mesa-venv/bin/python" -c 'import mesa; print(mesa.__version__)'), ABMFrameworksComparison Flocking small/large (model built inside the clock, as its script does)"
(cd "$abmfc/Flocking/Mesa" && "$OLDPWD/$out/mesa-venv/bin/python" "$OLDPWD/scripts/peers/mesa_flocking.py" . "$runs") | tee -a "$peers"
ours small large --runs $((runs * 4)) --peers "$peers"

for n in 1000 10000 100000; do
  side=$(python3 -c "import math; print(f'{math.sqrt($n / 0.1):.4f}')")
  echo "== krABMaga 0.6.2 flockers, $n birds"
  "$krabmaga" "$n" "$runs" | tee -a "$peers"
  ours --birds "$n" --side "$side" --vision 10 --steps 200 --rules krabmaga --runs "$runs" --peers "$peers"
  ours --birds "$n" --side "$side" --vision 10 --steps 200 --rules agents --runs "$runs" --peers "$peers"
done
