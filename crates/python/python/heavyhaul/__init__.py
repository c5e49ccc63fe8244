"""heavyhaul: cooperative control of heavy-haul group trains from Python.

A thin layer over the Rust library: every run is carried out in Rust with the GIL released.

>>> import heavyhaul
>>> run = heavyhaul.run("scenarios/paper.toml", controller="mpc", condition="wet", steps=200)
>>> run.metrics["followers"][0]["train"]
2
"""

from ._heavyhaul import (
    ClosedLoop,
    Run,
    Scenario,
    ScenarioError,
    SimulationError,
    __version__,
    adhesion,
    check,
    run,
)

__all__ = [
    "ClosedLoop",
    "Run",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "__version__",
    "adhesion",
    "check",
    "run",
]
