"""Benchmark (not a test): heavyhaul.sweep on a Dask local cluster against the same runs one by
one, and heavyhaul.run against the command line's run of the same scenario.

    .venv/bin/python crates/python/bench/sweep_bench.py [--seeds 8] [--workers 2] [--rounds 3] [--repeats 11]

Prints the wall times and their ratios (targets: sweep <= 0.7 x serial on 2 worker processes;
heavyhaul.run within 5 % of `heavyhaul run`).
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import tempfile
import time

import heavyhaul
from heavyhaul._sweep import flatten

ROOT = pathlib.Path(__file__).resolve().parents[3]
PAPER = ROOT / "scenarios" / "paper.toml"
GRID = {"condition": ["dry", "wet"], "rho": [1.0, 1.5]}


def serial(seeds):
    rows = []
    for condition in GRID["condition"]:
        for rho in GRID["rho"]:
            for seed in seeds:
                run = heavyhaul.run(PAPER, condition=condition, rho=rho, seed=seed)
                rows.append(flatten(run.metrics))
    return rows


def serial_one_core(seeds):
    """The same runs one by one in one Rust call on this thread, the followers of a step decided
    in sequence: what one core does (heavyhaul.run gives a run's followers the spare cores)."""
    runs = [{"condition": c, "rho": r, "seed": s} for c in GRID["condition"] for r in GRID["rho"] for s in seeds]
    return [flatten(m) for m in heavyhaul._heavyhaul.run_batch(heavyhaul.Scenario.from_file(PAPER), runs)]


def sweep_against_serial(seeds, workers, rounds):
    """Sweep and serial runs alternated over `rounds` rounds (the order flipped each round), so
    that a slow stretch of a shared machine hits both; the ratio is given per round and as the
    median. The cluster is started once, before the first round, and its start is reported apart."""
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(cluster)
    client.wait_for_workers(workers)
    started = time.perf_counter() - t0
    print(f"{4 * len(seeds)} runs of {PAPER.name} (2 conditions x 2 rho x {len(seeds)} seeds, tube-mpc)")
    print(f"  local cluster of {workers} worker processes started in {started:.1f} s (not counted below)")
    ratios, ratios_one, same = [], [], True
    order = ("sweep", "serial", "one_core")
    try:
        for r in range(rounds):
            times = {}
            for which in (order if r % 2 == 0 else order[::-1]):
                t0 = time.perf_counter()
                if which == "sweep":
                    table = heavyhaul.sweep(PAPER, grid=GRID, seeds=seeds, client=client, progress=False)
                elif which == "serial":
                    rows = serial(seeds)
                else:
                    rows_one = serial_one_core(seeds)
                times[which] = time.perf_counter() - t0
            same &= all({k: row[k] for k in ref} == ref for row, ref in zip(table.to_dict("records"), rows))
            same &= rows_one == rows
            ratios.append(times["sweep"] / times["serial"])
            ratios_one.append(times["sweep"] / times["one_core"])
            print(
                f"  round {r + 1}: serial heavyhaul.run {times['serial']:6.2f} s, one core {times['one_core']:6.2f} s,"
                f" sweep {times['sweep']:6.2f} s  ({ratios[-1]:.2f} x serial, {ratios_one[-1]:.2f} x one core)"
            )
    finally:
        client.close()
        cluster.close()
    print(f"  median ratio over {rounds} rounds: {statistics.median(ratios):.2f} x serial heavyhaul.run (target <= 0.7),"
          f" {statistics.median(ratios_one):.2f} x one core")
    print(f"  same table as serial (both ways) in every round: {same}")


def overhead(repeats):
    cli = pathlib.Path(os.environ.get("HEAVYHAUL_BIN", ROOT / "target" / "release" / "heavyhaul"))
    t_cli, t_py = [], []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(repeats):  # alternated, so that a slow stretch of the machine hits both
            t0 = time.perf_counter()
            subprocess.run([str(cli), "run", str(PAPER), "--no-timing", "--out", out], check=True, capture_output=True)
            t_cli.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            heavyhaul.run(PAPER)
            t_py.append(time.perf_counter() - t0)
    a, b = statistics.median(t_cli), statistics.median(t_py)
    print(f"one run of {PAPER.name} (tube-mpc, dry, 2000 steps), median of {repeats}")
    print(f"  heavyhaul run (CLI, process and files included)  {a:6.3f} s")
    print(f"  heavyhaul.run (Python)                           {b:6.3f} s  ({100 * (b / a - 1):+.1f} %)")


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--repeats", type=int, default=11)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    print("load average before: %.2f %.2f %.2f (%d cores)" % (*os.getloadavg(), os.cpu_count()))
    sweep_against_serial(list(range(args.seeds)), args.workers, args.rounds)
    overhead(args.repeats)
    print("load average after: %.2f %.2f %.2f" % os.getloadavg())
