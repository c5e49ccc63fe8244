"""heavyhaul: cooperative control of heavy-haul group trains from Python.

A thin layer over the Rust library: every run is carried out in Rust with the GIL released.

>>> import heavyhaul
>>> run = heavyhaul.run("scenarios/paper.toml", controller="mpc", condition="wet", steps=200)
>>> run.metrics["followers"][0]["train"]
2
>>> table = heavyhaul.sweep("scenarios/paper.toml", grid={"condition": ["dry", "wet"], "steps": [200]}, seeds=range(4))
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
    merge_risk,
    risk,
    run,
)
from ._risk import risk_on_dask
from ._sweep import sweep

# The exceptions are made in the extension module; naming them by the package lets them be
# pickled (a sweep's worker raises them on another process).
ScenarioError.__module__ = "heavyhaul"
SimulationError.__module__ = "heavyhaul"

__all__ = [
    "ClosedLoop",
    "Run",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "__version__",
    "adhesion",
    "check",
    "merge_risk",
    "risk",
    "risk_on_dask",
    "run",
    "sweep",
]
