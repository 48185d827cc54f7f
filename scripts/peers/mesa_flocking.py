"""Times Mesa on ABMFrameworksComparison's Flocking (its `Flocking/Mesa/Flocking.py` and `boid.py`,
unchanged), as its `benchmark_flocking.py` does: a model built and stepped 100 times per run, the
median over the runs; `small` is 200 birds on 100x100 with vision 5, `large` 400 on 150x150 with
vision 15. Used by scripts/flocking-peers.sh.

Usage: python mesa_flocking.py MESA_DIR RUNS. Prints `mesa small MS` and `mesa large MS`.
"""

import random
import sys
import timeit

sys.path.insert(0, sys.argv[1])
from Flocking import BoidFlockers  # noqa: E402

runs = max(1, int(sys.argv[2]))
random.seed(42)


def run(seed, population, width, height, vision):
    flock = BoidFlockers(seed, population, width, height, vision)
    for _ in range(100):
        flock.step()


for name, (population, side, vision) in (("small", (200, 100, 5)), ("large", (400, 150, 15))):
    times = sorted(
        timeit.timeit(lambda: run(random.randint(1, 10000), population, side, side, vision), number=1)
        for _ in range(runs)
    )
    print(f"mesa {name} {times[len(times) // 2] * 1e3:.1f}", flush=True)
