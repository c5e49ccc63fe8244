"""Driving the closed loop by hand gives the same run as heavyhaul.run."""

import numpy as np

import heavyhaul


def test_stepping_by_hand_equals_run(paper_toml):
    steps = 90
    loop = heavyhaul.ClosedLoop(paper_toml, controller="tube-mpc", condition="wet", steps=steps)
    trains = heavyhaul.Scenario.from_file(paper_toml).trains
    records = []
    while not loop.done:
        rec = loop.step()
        assert len(rec["rows"]) == trains
        assert [r["train"] for r in rec["rows"]] == list(range(1, trains + 1))
        records.append(rec)
    assert len(records) == steps
    finished = loop.finish()
    reference = heavyhaul.run(paper_toml, controller="tube-mpc", condition="wet", steps=steps)
    assert finished.metrics == reference.metrics
    speeds = [r["speed_mps"] for rec in records for r in rec["rows"]]
    np.testing.assert_array_equal(np.array(speeds), reference.timeseries["speed_mps"])


def test_a_step_past_the_end_raises(paper_toml):
    loop = heavyhaul.ClosedLoop(paper_toml, controller="pid", steps=2)
    loop.step()
    loop.step()
    assert loop.done
    try:
        loop.step()
    except heavyhaul.SimulationError as e:
        assert "over" in str(e)
    else:
        raise AssertionError("stepping a finished loop must raise")
