"""heavyhaul.run against the command line: the same scenario gives the same numbers."""

import csv
import json
import subprocess
import threading
import time

import numpy as np
import pytest

import heavyhaul

STEPS = 240


def cli_run(cli, scenario, out, *args):
    subprocess.run(
        [str(cli), "run", str(scenario), "--out", str(out), "--no-timing", "--steps", str(STEPS), *args],
        check=True,
        capture_output=True,
    )
    with open(out / "metrics.json") as f:
        metrics = json.load(f)
    with open(out / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return metrics, rows


@pytest.mark.parametrize("controller,condition", [("tube-mpc", "dry"), ("mpc", "snow"), ("pid", "wet")])
def test_metrics_equal_metrics_json(cli, paper_toml, tmp_path, controller, condition):
    metrics, _ = cli_run(cli, paper_toml, tmp_path, "--controller", controller, "--condition", condition)
    run = heavyhaul.run(paper_toml, controller=controller, condition=condition, steps=STEPS)
    assert run.metrics == metrics
    assert run.metrics["controller"] == controller
    assert run.metrics["condition"] == condition


def test_timeseries_columns_equal_the_csv(cli, paper_toml, tmp_path):
    _, rows = cli_run(cli, paper_toml, tmp_path, "--controller", "mpc", "--rho", "1.5", "--seed", "7")
    run = heavyhaul.run(str(paper_toml), controller="mpc", rho=1.5, seed=7, steps=STEPS)
    ts = run.timeseries
    assert list(ts) == list(rows[0])
    lengths = {name: len(col) for name, col in ts.items()}
    assert set(lengths.values()) == {len(rows)}
    assert len(rows) == STEPS * heavyhaul.Scenario.from_file(paper_toml).trains
    for name, col in ts.items():
        assert isinstance(col, np.ndarray), name
        expected = [r[name] for r in rows]
        if col.dtype.kind == "f":
            np.testing.assert_array_equal(col, np.array(expected, dtype=float), err_msg=name)
        elif col.dtype.kind in "iu":
            np.testing.assert_array_equal(col, np.array(expected, dtype=np.int64), err_msg=name)
        elif col.dtype.kind == "b":
            assert [str(v).lower() for v in col] == expected, name
        else:
            assert list(col) == expected, name


def test_the_same_seed_gives_the_same_run(paper_toml):
    a = heavyhaul.run(paper_toml, controller="tube-mpc", seed=11, steps=120)
    b = heavyhaul.run(paper_toml, controller="tube-mpc", seed=11, steps=120)
    c = heavyhaul.run(paper_toml, controller="tube-mpc", seed=12, steps=120)
    assert a.metrics == b.metrics
    np.testing.assert_array_equal(a.timeseries["speed_mps"], b.timeseries["speed_mps"])
    assert a.metrics != c.metrics


def test_events_are_dicts(paper_toml):
    run = heavyhaul.run(paper_toml, controller="pid", steps=60)
    assert isinstance(run.events, list)
    for e in run.events:
        assert set(e) == {"time_s", "step", "train", "kind", "detail"}


def test_runs_release_the_gil(paper_toml):
    """A Python thread keeps running while a run is in Rust."""
    done = threading.Event()
    ticks_during_run = []

    def worker():
        heavyhaul.run(paper_toml, controller="mpc", steps=600)
        done.set()

    t = threading.Thread(target=worker)
    ticks = 0
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    ticks_during_run.append(ticks)
    t.join()
    assert ticks_during_run[0] > 20


def test_to_pandas_when_installed(paper_toml):
    pd = pytest.importorskip("pandas")
    run = heavyhaul.run(paper_toml, controller="pid", steps=40)
    frame = run.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(run.timeseries)
    assert len(frame) == len(run.timeseries["time_s"])
