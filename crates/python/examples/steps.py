"""Steps a scenario from Python on one core, for the instruction counts of docs/PYTHON.md:

    valgrind --tool=callgrind python crates/python/examples/steps.py extractor 50 200 loop

Five fresh simulations of NAME with ROBOTS robots, each stepped STEPS times, by a loop of
``sim.step()`` (``loop``) or by one ``sim.step(STEPS)`` (``one``): what
``target/release/examples/reference time NAME ROBOTS STEPS serial`` does in Rust alone.
"""

import sys

import altruist

name, robots, steps, mode = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
scenario = altruist.Scenario.builtin(name)
scenario.set_robot_count(robots)
for _ in range(5):
    sim = altruist.Simulation(scenario)
    sim.set_parallel(False)
    if mode == "loop":
        for _ in range(steps):
            sim.step()
    else:
        sim.step(steps)
