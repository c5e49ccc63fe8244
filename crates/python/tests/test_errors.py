"""Bad input raises heavyhaul.ScenarioError with the command line's message."""

import subprocess

import pytest

import heavyhaul


def cli_error(cli, *args):
    p = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)
    assert p.returncode != 0
    return p.stderr


def test_bad_scenario_file_message_equals_the_cli(cli, paper_toml, tmp_path):
    text = paper_toml.read_text().replace("wagon_count = 54", "wagon_count = -3")
    text = text.replace("[pid]", "[pid]\nkq = 1.0")
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("../data/tracks/default.csv", str(paper_toml.parents[1] / "data/tracks/default.csv")))
    with pytest.raises(heavyhaul.ScenarioError) as err:
        heavyhaul.Scenario.from_file(bad)
    message = str(err.value)
    assert "wagon_count" in message and "kq" in message
    stderr = cli_error(cli, "check", bad)
    for line in message.splitlines():
        assert line in stderr


def test_missing_file(tmp_path):
    with pytest.raises(heavyhaul.ScenarioError) as err:
        heavyhaul.run(tmp_path / "nope.toml")
    assert "nope.toml" in str(err.value)


@pytest.mark.parametrize(
    "kwargs,word",
    [({"controller": "lqr"}, "controller"), ({"condition": "icy"}, "icy"), ({"rho": -1.0}, "rho"), ({"steps": 0}, "steps")],
)
def test_bad_arguments(paper_toml, kwargs, word):
    with pytest.raises(heavyhaul.ScenarioError) as err:
        heavyhaul.run(paper_toml, **kwargs)
    assert word in str(err.value)


def test_scenario_error_is_a_value_error():
    assert issubclass(heavyhaul.ScenarioError, ValueError)


BAD_NUMBERS = [
    ({"seed": -3}, "--seed"),
    ({"seed": 2**70}, "--seed"),
    ({"seed": 1.5}, "--seed"),
    ({"seed": "7"}, "--seed"),
    ({"steps": -1}, "--steps"),
    ({"steps": 2**70}, "--steps"),
    ({"rho": "high"}, "--rho"),
]


@pytest.mark.parametrize("kwargs,flag", BAD_NUMBERS)
def test_bad_numbers_raise_scenario_errors_everywhere(paper_toml, kwargs, flag):
    """A negative, huge or mistyped number is a ScenarioError naming the flag, never an
    OverflowError or TypeError, in every call that takes run overrides."""
    scenario = heavyhaul.Scenario.from_file(paper_toml)
    calls = [
        lambda: heavyhaul.run(paper_toml, **kwargs),
        lambda: heavyhaul.ClosedLoop(paper_toml, **kwargs),
        lambda: scenario.with_overrides(**kwargs),
    ]
    for call in calls:
        with pytest.raises(heavyhaul.ScenarioError) as err:
            call()
        assert flag in str(err.value) and repr(kwargs[next(iter(kwargs))]) in str(err.value)


def test_a_missing_sweep_dependency_names_the_extra(paper_toml, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pandas" else real(name, *a))
    with pytest.raises(ModuleNotFoundError) as err:
        heavyhaul.sweep(paper_toml, seeds=[1])
    assert "pandas" in str(err.value) and "heavyhaul[sweep]" in str(err.value)
