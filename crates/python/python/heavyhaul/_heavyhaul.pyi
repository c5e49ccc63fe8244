"""Type stubs of heavyhaul's Rust extension."""

from os import PathLike
from typing import Any, Dict, List, Optional, Union

import numpy as np

__version__: str

_Path = Union[str, PathLike[str]]

class ScenarioError(ValueError):
    """A scenario, track or argument heavyhaul cannot use: names the file, key, value and what is allowed."""

class SimulationError(RuntimeError):
    """A run that could not be carried out (for example an i/o failure, or stepping a finished loop)."""

class Scenario:
    """A checked scenario (SI inside) plus the overrides its runs apply."""

    @staticmethod
    def from_file(path: _Path) -> "Scenario":
        """Loads and checks a scenario file; every problem is reported at once."""
    @staticmethod
    def from_dict(d: Dict[str, Any], base_dir: Optional[_Path] = None) -> "Scenario":
        """Builds a scenario from the file's sections, checked as a file is."""
    def to_dict(self) -> Dict[str, Any]:
        """The file's sections, units in the keys; `track_file` resolved."""
    def to_toml(self) -> str:
        """The scenario as TOML text, every key written out."""
    def with_overrides(
        self,
        condition: Optional[str] = None,
        rho: Optional[float] = None,
        seed: Optional[int] = None,
        controller: Optional[str] = None,
        solver: Optional[str] = None,
        steps: Optional[int] = None,
    ) -> "Scenario":
        """A copy whose runs use these values instead of the scenario's."""
    def check_consistency(self) -> None:
        """Raises ScenarioError if the settings contradict each other (Theorem 1 for k_tube, ...)."""
    @property
    def overrides(self) -> Dict[str, Any]:
        """What with_overrides set: condition, rho, seed, controller, solver, steps (None: the scenario's)."""
    @property
    def name(self) -> str: ...
    @property
    def trains(self) -> int: ...
    @property
    def condition(self) -> str:
        """The rail condition runs use, after the overrides."""
    def __eq__(self, other: object) -> bool: ...

class Run:
    """A finished run."""

    @property
    def metrics(self) -> Dict[str, Any]:
        """Exactly the content of metrics.json."""
    @property
    def timeseries(self) -> Dict[str, np.ndarray]:
        """One array per timeseries.csv column, all of one length (a row per train per step)."""
    @property
    def events(self) -> List[Dict[str, Any]]:
        """Faults, fallbacks and mode changes, in order."""
    def to_pandas(self) -> Any:
        """The time series as a pandas DataFrame (needs pandas)."""
    def to_polars(self) -> Any:
        """The time series as a polars DataFrame (needs polars)."""

class ClosedLoop:
    """A closed-loop run driven one control step at a time."""

    def __init__(
        self,
        scenario: Union[Scenario, _Path],
        controller: Optional[str] = None,
        condition: Optional[str] = None,
        rho: Optional[float] = None,
        seed: Optional[int] = None,
        steps: Optional[int] = None,
        solver: Optional[str] = None,
    ) -> None: ...
    def step(self) -> Dict[str, Any]:
        """Advances one step: `step`, `time_s`, `string_infeasible`, `rows` (a dict per train), `events`."""
    @property
    def done(self) -> bool: ...
    @property
    def steps_done(self) -> int: ...
    def finish(self) -> Run:
        """Ends the run and gives its Run (metrics over the steps done)."""

def run(
    scenario: Union[Scenario, _Path],
    controller: Optional[str] = None,
    condition: Optional[str] = None,
    rho: Optional[float] = None,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    solver: Optional[str] = None,
    record_timing: bool = False,
) -> Run:
    """Runs one closed-loop simulation with the GIL released; arguments override the scenario's."""

def run_batch(scenario: Union[Scenario, _Path], runs: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """Runs each dict of run() arguments (controller, condition, rho, seed, steps, solver) on one
    thread with the GIL released; their metrics, solve times not recorded (a sweep's task)."""

def adhesion(scenario: Optional[Union[Scenario, _Path]] = None) -> List[Dict[str, Any]]:
    """Per rail condition: peak creep speed, mu0, adhesion force limit, U_max/U_min at cruise, eta."""

def risk(
    scenario: Union[Scenario, _Path],
    event: str,
    controller: Optional[str] = None,
    condition: Optional[str] = None,
    rho: Optional[float] = None,
    seed: Optional[int] = None,
    steps: Optional[int] = None,
    runs: Optional[int] = None,
    per_level: Optional[int] = None,
    shard: Optional[str] = None,
) -> Dict[str, Any]:
    """`heavyhaul risk`: P(event) per train-km by subset simulation, the content of risk.json
    (`probability_per_train_km`, `ci95_low`, `ci95_high`, `runs`, ...); GIL released."""

def merge_risk(parts: List[Dict[str, Any]]) -> Dict[str, Any]:
    """`heavyhaul merge-risk`: the estimates of shards 1/N..N/N as one."""

def check(path: _Path) -> Dict[str, Any]:
    """What `heavyhaul check` finds: `file`, `designs` (one per rail condition), `line_warnings`
    (stretches a train cannot climb or hold: `condition`, `kind`, `start_m`, `end_m`,
    `worst_accel_mps2`; warnings only) and `text`."""
