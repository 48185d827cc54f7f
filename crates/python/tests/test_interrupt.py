"""Ctrl-C during a long ``step(10**6)`` is honoured within a second."""

import os
import signal
import subprocess
import sys
import time

SCRIPT = r"""
import signal, sys, time
import altruist

# Python turns SIGINT into KeyboardInterrupt only if it was not ignored when it started; a test
# run from a background job (SIGINT ignored) would pass that on to this child.
signal.signal(signal.SIGINT, signal.default_int_handler)

sim = altruist.Simulation(altruist.Scenario.builtin("extractor"), seed=1)
print("stepping", flush=True)
try:
    sim.step(10**6)
except KeyboardInterrupt:
    print(f"interrupted at step {sim.step_count}", flush=True)
    sys.exit(0)
print("finished", flush=True)
sys.exit(1)
"""


def test_keyboard_interrupt_stops_a_long_step_within_a_second():
    child = subprocess.Popen(
        [sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout.readline().strip() == "stepping"
        time.sleep(0.5)  # well inside the step: a million extractor steps take minutes
        sent = time.monotonic()
        os.kill(child.pid, signal.SIGINT)
        out, err = child.communicate(timeout=10)
        elapsed = time.monotonic() - sent
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 0, (out, err)
    assert out.startswith("interrupted at step "), (out, err)
    step = int(out.split()[-1])
    assert 0 < step < 10**6
    assert elapsed < 1.0, f"took {elapsed:.3f} s to stop"
