"""Experiments from Python give the command line's numbers, value for value."""

import csv
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import altruist

RUNS = 12


@pytest.fixture(scope="module")
def corridor_cli(altruist_cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("corridor")
    subprocess.run(
        [str(altruist_cli), "experiment", "corridor", "--runs", str(RUNS), "--seed", "3", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    with open(out / "runs.csv", newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:], json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def corridor_py():
    return altruist.experiment("corridor", runs=RUNS, seed=3, threads=2)


def same(field: str, value) -> bool:
    """Whether a CSV field (as the command line writes it) holds exactly `value`."""
    if value is None or value is pd.NA or (isinstance(value, float) and math.isnan(value)):
        return field in ("", "NaN")
    if isinstance(value, (bool, np.bool_)):
        return field == ("true" if value else "false")
    if isinstance(value, (int, np.integer)):
        return field == str(int(value))
    if isinstance(value, (float, np.floating)):
        return float(field) == float(value) and field != ""
    return field == str(value)


def test_runs_dataframe_equals_runs_csv_value_for_value(corridor_cli, corridor_py):
    header, rows, _ = corridor_cli
    df = corridor_py.runs
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == header
    assert len(df) == len(rows) == 5 * RUNS  # the four robot types of §4.2 and ORCA
    for i, row in enumerate(rows):
        for j, field in enumerate(row):
            value = df.iat[i, j]
            assert same(field, value), (i, header[j], field, value)


def test_summary_equals_summary_json(corridor_cli, corridor_py):
    _, _, summary = corridor_cli
    # The command line adds what produced its file (version, commit, resolved scenario) and the
    # digests of the files beside it with its own seal; the results themselves must be equal,
    # field for field.
    assert "provenance" in summary and "files" in summary and len(summary["self_sha256"]) == 64
    results = {k: v for k, v in summary.items() if k not in ("provenance", "files", "self_sha256")}
    assert corridor_py.summary == results
    assert corridor_py.name == "corridor"
    assert "random" in corridor_py.table.lower() or "type" in corridor_py.table.lower()


def test_numeric_columns_have_numeric_dtypes(corridor_py):
    df = corridor_py.runs
    assert df["time"].dtype == np.float64
    assert df["seed"].dtype == np.uint64
    assert df.groupby("type")["time"].mean().size == 5


def test_the_thread_count_does_not_change_the_numbers(corridor_py):
    one = altruist.experiment("corridor", runs=RUNS, seed=3, threads=1)
    pd.testing.assert_frame_equal(one.runs, corridor_py.runs)


def test_overrides_as_keyword_arguments():
    a = altruist.experiment("corridor", runs=2, seed=1, robots__perception_range=3.0)
    b = altruist.experiment("corridor", runs=2, seed=1, **{"robots.perception_range": 3.0})
    pd.testing.assert_frame_equal(a.runs, b.runs)
    assert "robots.perception_range=3.0" in json.dumps(a.summary)


def test_corridor_types_as_a_list_or_a_string(corridor_py):
    # `--types` of the command line: the named types only, with the same runs as in the full study.
    for types in (["sliding", "random"], "random,sliding"):
        some = altruist.experiment("corridor", runs=RUNS, seed=3, experiment__types=types)
        assert [t["name"] for t in some.summary["types"]] == ["random", "sliding"]
        full = corridor_py.runs[corridor_py.runs["type"].isin(["random", "sliding"])].reset_index(drop=True)
        pd.testing.assert_frame_equal(some.runs, full)
    with pytest.raises(ValueError, match="each type at most once"):
        altruist.experiment("corridor", runs=2, experiment__types=["random", "random"])


def test_experiment_errors_are_value_errors():
    with pytest.raises(ValueError, match="unknown experiment `nope`: expected one of corridor"):
        altruist.experiment("nope")
    with pytest.raises(ValueError, match="at least 2 runs"):
        altruist.experiment("corridor", runs=1)
    with pytest.raises(ValueError, match="at least 1 thread"):
        altruist.experiment("corridor", runs=2, threads=0)
    with pytest.raises(ValueError, match=r"unknown parameter `model\.alhpa`"):
        altruist.experiment("corridor", runs=2, model__alhpa=0.3)
    assert altruist.experiment_names() == ["corridor", "deadlock", "recruitment", "alpha", "orca", "extractor", "network"]


def test_a_refused_experiment_raises_value_error_and_the_interpreter_lives_on():
    # The command line's limits, from the same library: the thread count...
    with pytest.raises(ValueError, match=r"^threads=1000000: at most \d+ \(4 × the \d+ cores of this machine\)$"):
        altruist.experiment("corridor", runs=10, threads=10**6)
    # ...and the memory of 10^12 runs, under an address-space limit of 2 GiB (issue 29): a
    # ValueError naming the limit, where the runs used to abort the interpreter.
    prlimit = shutil.which("prlimit")
    assert prlimit, "prlimit (util-linux) is on every Debian machine"
    code = (
        "import altruist\n"
        "try:\n"
        "    altruist.experiment('corridor', runs=10**12)\n"
        "except ValueError as e:\n"
        "    print('refused:', e)\n"
        "print('alive')\n"
    )
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run(
        [prlimit, "--as=2147483648", sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[-1] == "alive", out.stdout
    assert lines[0].startswith("refused: runs=1000000000000: 1000000000000 runs per arm would take about "), lines
    assert "of memory, above the budget of" in lines[0] and "RLIMIT_AS" in lines[0], lines
