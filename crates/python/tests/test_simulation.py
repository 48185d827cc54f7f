"""Stepping from Python: the same positions as Rust to the bit, arrays without per-robot objects,
the GIL released, pictures, maps and errors."""

import math
import os
import shutil
import subprocess
import sys
import threading
import time
import tracemalloc

import numpy as np
import pytest

import altruist


@pytest.fixture
def extractor():
    return altruist.Simulation(altruist.Scenario.builtin("extractor"), seed=1)


def rust_positions(reference, scenario, steps, seed):
    out = subprocess.run(
        [str(reference), "positions", scenario, str(steps), str(seed)], check=True, capture_output=True, text=True
    ).stdout
    rows = [line.split() for line in out.splitlines()]
    assert [int(r[0]) for r in rows] == list(range(len(rows)))
    bits = np.array([[int(r[1], 16), int(r[2], 16)] for r in rows], dtype=np.uint32)
    return bits.view(np.float32)


@pytest.mark.parametrize("seed", [1, 7])
def test_positions_equal_rust_to_the_bit_after_500_steps(reference_stepper, seed):
    sim = altruist.Simulation(altruist.Scenario.builtin("extractor"), seed=seed)
    # Stepped in uneven chunks, as a notebook does: the chunking must not change anything.
    for n in (1, 99, 150, 250):
        sim.step(n)
    assert sim.step_count == 500
    expected = rust_positions(reference_stepper, "extractor", 500, seed)
    got = sim.positions()
    assert got.shape == expected.shape == (50, 2)
    assert np.array_equal(got.view(np.uint32), expected.view(np.uint32))


def test_arrays_have_the_right_shapes_and_dtypes(extractor):
    extractor.step(20)
    n = len(extractor)
    assert n == extractor.robot_count == 50
    for array, shape, dtype in [
        (extractor.positions(), (n, 2), np.float32),
        (extractor.velocities(), (n, 2), np.float32),
        (extractor.tasks(), (n,), np.uint8),
        (extractor.satisfaction()[0], (n,), np.float32),
        (extractor.satisfaction()[1], (n,), np.float32),
        (extractor.emitting(), (n,), np.bool_),
        (extractor.energy(), (n,), np.float32),
        (extractor.load(), (n,), np.float32),
    ]:
        assert array.shape == shape and array.dtype == dtype
        assert array.flags.c_contiguous
    p, i = extractor.satisfaction()
    assert np.all((-1 <= p) & (p <= 1)) and np.all((-1 <= i) & (i <= 1))
    assert extractor.tasks().max() < len(altruist.ACTIVITY_NAMES)
    counts = np.bincount(extractor.tasks(), minlength=len(altruist.ACTIVITY_NAMES))
    assert dict(zip(altruist.ACTIVITY_NAMES, counts.tolist())) == extractor.metrics()["activities"]


def test_arrays_are_one_buffer_not_one_object_per_robot():
    scenario = altruist.Scenario.builtin("extractor-large")
    scenario.set_robot_count(20_000)
    sim = altruist.Simulation(scenario, seed=1)
    sim.positions()  # warm up NumPy's own caches
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    xy = sim.positions()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    # Python-level allocations for 20,000 robots: a handful of blocks (the array object), not
    # 20,000 floats or tuples.
    blocks = sum(stat.count_diff for stat in after.compare_to(before, "filename") if stat.count_diff > 0)
    assert blocks < 50, blocks
    assert xy.shape == (20_000, 2)
    assert xy.base is not None, "the array wraps the Rust buffer instead of copying into NumPy"
    assert xy.nbytes == 20_000 * 2 * 4


def test_metrics_and_frame(extractor):
    extractor.step(100)
    m = extractor.metrics()
    assert m["step"] == 100 and m["overlaps"] == 0
    assert sum(m["activities"].values()) == 50
    assert set(m) >= {"delivered", "extracted", "mean_personal", "mean_interactive", "first_arrival"}
    f = extractor.frame()
    assert f["step"] == 100 and f["metrics"] == m
    assert len(f["mines"]) == 3
    assert np.array_equal(f["robots"]["position"], extractor.positions())
    assert np.array_equal(f["robots"]["interactive"], extractor.satisfaction()[1])


def test_surface_pictures_and_obstacles(extractor, tmp_path):
    extractor.step(200)
    z = extractor.surface()
    walls = extractor.obstacles()
    assert z.dtype == np.float32 and walls.dtype == np.bool_
    assert z.shape == walls.shape == (100, 160)  # the extractor map: 160 × 100 cells
    assert walls.any() and not walls.all()
    extractor.snapshot_png(tmp_path / "s.png")
    extractor.surface_png(tmp_path / "z.png")
    for name in ("s.png", "z.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_seed_changes_the_run():
    s = altruist.Scenario.builtin("extractor")
    a, b = altruist.Simulation(s, seed=1), altruist.Simulation(s, seed=2)
    a.step(50)
    b.step(50)
    assert not np.array_equal(a.positions(), b.positions())
    assert altruist.Simulation(s, seed=3).scenario.seed == 3


def test_the_gil_is_released_while_stepping():
    sim = altruist.Simulation(altruist.Scenario.builtin("extractor-large"), seed=1)
    started = time.perf_counter()
    sim.step(1)
    steps = max(1, math.ceil(0.3 / (time.perf_counter() - started)))
    stamps = []
    done = threading.Event()

    def count():
        i = 0
        while not done.is_set():
            i += 1
            if i % 100 == 0:
                stamps.append(time.perf_counter())

    worker = threading.Thread(target=count)
    worker.start()
    try:
        t0 = time.perf_counter()
        sim.step(steps)
        t1 = time.perf_counter()
    finally:
        done.set()
        worker.join()
    # Holding the GIL, the step would let no Python code run between t0 and t1 (the margins
    # leave room for the interpreter's switch interval on the way in and out).
    margin = 2 * sys.getswitchinterval()
    inside = [t for t in stamps if t0 + margin < t < t1 - margin]
    assert t1 - t0 > 4 * margin
    assert len(inside) > 0


MOVINGAI = """type octile
height 12
width 20
map
....................
....................
..@@@@@@@@..........
..@.................
..@.................
..@.......@@@@@@....
..........@.........
..........@.........
....................
....................
....................
....................
"""


def test_on_map_places_base_and_mines(tmp_path):
    path = tmp_path / "room.map"
    path.write_text(MOVINGAI)
    m = altruist.load_map(path)
    assert (m.width, m.height) == (20, 12)
    assert m.path == path and m.resolution == 1.0 and m.origin == (0.0, 0.0)
    cells = m.cells()
    assert cells.shape == (12, 20) and cells.dtype == np.uint8
    assert cells[2, 2] == 1 and cells[0, 0] == 0
    assert m.stats()["occupied"] == int((cells == 1).sum())
    scenario = altruist.Scenario.builtin("extractor")
    scenario.set("robots.count", 10)
    for source in (m, str(path), path):
        sim = altruist.Simulation.on_map(source, scenario, seed=4)
        sim.step(30)
        assert len(sim) == 10 and sim.metrics()["overlaps"] == 0
    a = altruist.Simulation.on_map(path, scenario, seed=4)
    b = altruist.Simulation.on_map(path, scenario, seed=4)
    assert a.scenario == b.scenario, "the same seed places the same base and mines"


def test_missing_map_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.map"):
        altruist.load_map(tmp_path / "nowhere.map")
    with pytest.raises(FileNotFoundError):
        altruist.Simulation.on_map(tmp_path / "nowhere.yaml")


def test_malformed_map_is_a_value_error_with_position(tmp_path):
    path = tmp_path / "bad.map"
    path.write_text("type octile\nheight 1\nwidth 3\nmap\n.?.\n")
    with pytest.raises(ValueError, match=r"bad\.map:5:2: unknown map character '\?'"):
        altruist.load_map(path)
    with pytest.raises(ValueError, match="unsupported|extension"):
        altruist.load_map(tmp_path / "map.txt")


def test_a_map_file_scenario_needs_on_map():
    s = altruist.Scenario.builtin("extractor")
    s.set("world.map", {"kind": "file", "file": "depot.yaml"})
    with pytest.raises(ValueError, match="load it first"):
        altruist.Simulation(s)


def test_a_rust_panic_is_an_exception_not_a_crash():
    with pytest.raises(altruist.InternalError, match="internal error.*boom") as e:
        altruist._native._panic("boom")
    assert isinstance(e.value, RuntimeError)
    # The interpreter is still fine.
    assert altruist.Simulation(altruist.Scenario.builtin("corridor")).step_count == 0


def test_a_huge_map_image_is_refused_from_its_header_and_the_interpreter_lives_on(tmp_path):
    # A 33-byte PNG whose header says 16384 × 16384 pixels (issue 29): under an address-space
    # limit of 2 GiB the load is refused before decoding, naming the need and the budget, as
    # `altruist run --map` does; the interpreter lives on.
    import struct
    import zlib

    ihdr = struct.pack(">IIBBBBB", 16384, 16384, 8, 0, 0, 0, 0)
    chunk = struct.pack(">I", 13) + b"IHDR" + ihdr + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr))
    (tmp_path / "huge.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk)
    prlimit = shutil.which("prlimit")
    assert prlimit, "prlimit (util-linux) is on every Debian machine"
    code = (
        "import altruist\n"
        "try:\n"
        "    altruist.load_map('huge.png')\n"
        "except ValueError as e:\n"
        "    print('refused:', e)\n"
        "print('alive')\n"
    )
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run(
        [prlimit, "--as=2147483648", sys.executable, "-c", code],
        capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[-1] == "alive", out.stdout
    assert lines[0].startswith("refused: huge.png: "), lines
    assert "16384 × 16384" in lines[0] and "needs about " in lines[0], lines
    assert "the memory budget is " in lines[0] and "RLIMIT_AS" in lines[0], lines
