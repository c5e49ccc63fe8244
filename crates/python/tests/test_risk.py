"""heavyhaul.risk: the command line's estimate from Python, shards on Dask merged as
`merge-risk` merges them, and bad arguments raised as ScenarioError."""

import json
import subprocess

import pytest

import heavyhaul

# Short runs at a large ρ: a safety breach in a few per cent of the runs.
ARGS = dict(rho=22.0, steps=40, runs=300, per_level=50)


def test_risk_equals_the_command_line(paper_toml, cli, tmp_path):
    got = heavyhaul.risk(paper_toml, "safety", shard="1/2", **ARGS)
    subprocess.run(
        [str(cli), "risk", str(paper_toml), "--event", "safety", "--rho", "22", "--steps", "40",
         "--runs", "300", "--per-level", "50", "--shard", "1/2", "--out", str(tmp_path)],
        check=True, capture_output=True,
    )
    want = json.loads((tmp_path / "risk.json").read_text())
    assert got == want
    assert got["reached"] and 0 < got["ci95_low"] <= got["probability_per_train_km"] <= got["ci95_high"]


def test_shards_on_dask_merge_into_the_mean_of_their_estimates(paper_toml):
    pytest.importorskip("distributed")
    merged = heavyhaul.risk_on_dask(paper_toml, "safety", shards=2, **ARGS)
    parts = [heavyhaul.risk(paper_toml, "safety", shard=f"{k}/2", **ARGS) for k in (1, 2)]
    mean = sum(p["probability_per_run"] for p in parts) / 2
    assert merged["probability_per_run"] == pytest.approx(mean, rel=1e-15)
    assert merged["runs"] == sum(p["runs"] for p in parts)
    # The workers get the scenario as a dict, whose TOML form (the fingerprint) names the track
    # otherwise; everything else is the same estimate.
    again = heavyhaul.merge_risk(parts)
    same = lambda d: {k: v for k, v in d.items() if k != "scenario_fingerprint"}
    assert same(merged) == same(again)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(event="derailment"), "event"),
        (dict(event="safety", per_level=55), "per_level"),
        (dict(event="safety", runs=10), "runs"),
        (dict(event="safety", shard="3/2"), "shard"),
        (dict(event="safety", seed=-1), "seed"),
    ],
)
def test_bad_arguments_raise_scenario_error_naming_them(paper_toml, kwargs, word):
    with pytest.raises(heavyhaul.ScenarioError, match=word):
        heavyhaul.risk(paper_toml, **kwargs)
