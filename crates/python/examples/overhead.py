"""The overhead of stepping from Python against Rust (docs/PYTHON.md, "Overhead").

    python crates/python/examples/overhead.py target/release/examples/reference

For 50 robots (``extractor``) and 10,000 (``extractor-large``): nanoseconds per step, the best of
fresh runs interleaved seven times (the minimum is what a busy machine disturbs least), stepped by Rust alone (``reference time``), by a Python loop of ``sim.step()`` and
by one ``sim.step(n)`` call; on one core (``serial``: steadier on a busy machine) and on all.
"""

import subprocess
import sys
import time

import altruist

CASES = [("extractor", 50, 2000), ("extractor-large", 10_000, 40)]


def run_ns(scenario, steps, one_call, serial):
    sim = altruist.Simulation(scenario)
    sim.set_parallel(not serial)
    started = time.perf_counter()
    if one_call:
        sim.step(steps)
    else:
        for _ in range(steps):
            sim.step()
    return (time.perf_counter() - started) * 1e9 / steps


def main(reference):
    print("| robots | cores | Rust ns/step | Python `step()` loop ns/step | overhead | one `step(n)` ns/step | overhead |")
    print("|---:|---|---:|---:|---:|---:|---:|")
    for serial in (True, False):
        for name, robots, steps in CASES:
            scenario = altruist.Scenario.builtin(name)
            scenario.set_robot_count(robots)
            command = [reference, "time", name, str(robots), str(steps)] + (["serial"] if serial else [])
            rust = loop = call = float("inf")
            for _ in range(7):
                rust = min(rust, float(subprocess.run(command, check=True, capture_output=True, text=True).stdout))
                loop = min(loop, run_ns(scenario, steps, one_call=False, serial=serial))
                call = min(call, run_ns(scenario, steps, one_call=True, serial=serial))
            print(f"| {robots:,} | {'one' if serial else 'all'} | {rust:,.0f} | {loop:,.0f} | "
                  f"{100 * (loop / rust - 1):+.1f} % ({loop - rust:,.0f} ns) | {call:,.0f} | "
                  f"{100 * (call / rust - 1):+.1f} % |")


if __name__ == "__main__":
    main(sys.argv[1])
