"""Parameter sweeps on Dask: the Cartesian product of a grid and seeds, one tidy table.

The runs are grouped into batches (runs of one scenario variant); each batch is one Dask task
that runs all of its runs in Rust in one call (``_heavyhaul.run_batch``, the GIL released).
A batch takes every n-th run of its variant, so that each batch mixes the grid's points and the
batches last about as long (a batch of only the slowest point would finish last).
With ``out=DIR`` every batch is written to ``DIR/batch-<hash>.parquet``, named from the batch's
content (scenario, runs, parameters), so a rerun finds the batches already done and skips them.
"""

from __future__ import annotations

import contextlib
import copy
import difflib
import hashlib
import itertools
import json
import os
import pathlib
from typing import Any, Dict, Iterable, List, Optional, Sequence

from . import _heavyhaul
from ._heavyhaul import Scenario, ScenarioError

#: Grid keys that are a run's overrides (the arguments of ``heavyhaul.run``); every other key is
#: a dotted scenario key such as ``control.k_tube``.
RUN_KEYS = ("controller", "condition", "rho", "seed", "steps", "solver")

#: Part of every batch's name: a change of layout never reuses old files.
BATCH_FORMAT = "heavyhaul-sweep-batch/2"


def sweep(
    scenario,
    grid: Optional[Dict[str, Sequence[Any]]] = None,
    seeds: Optional[Iterable[int]] = None,
    client=None,
    out=None,
    batch_size: int = 8,
    controller: Optional[str] = None,
    progress: bool = True,
):
    """Runs every point of ``grid`` × ``seeds`` and returns one pandas DataFrame, a row per run.

    ``scenario`` is a ``Scenario`` (its ``with_overrides`` apply) or a path. ``grid`` maps keys
    to lists of values: run overrides (``controller``, ``condition``, ``rho``, ``seed``,
    ``steps``, ``solver``) or dotted scenario keys (``"control.k_tube"``,
    ``"leader.cruise_speed_kmh"``), set into ``scenario.to_dict()``. Bad keys and values raise
    ``ScenarioError`` naming the key before anything runs. ``seeds`` are the runs' seeds
    (default: the scenario's one); ``controller`` applies to every run unless the grid varies it.

    The columns are the grid keys and ``seed``, then every metric of metrics.json, nested keys
    joined by dots (``adjacent.max_spacing_error_m``), per follower ``train_<n>.<metric>``.
    Rows follow the grid's order (first key slowest, seeds fastest). Solve times are not
    recorded (zero), so the table is the same on any machine.

    ``client``: a ``dask.distributed.Client`` of any cluster; None starts a local cluster (one
    worker process per core, at most one per batch) and closes it afterwards. ``out``: a folder
    for one Parquet file per batch of ``batch_size`` runs; batches already there are read, not
    run again.
    ``progress``: a tqdm bar if tqdm is installed, else Dask's ``progress``.
    """
    _require("pandas", "distributed", *(["pyarrow"] if out is not None else []))
    import pandas as pd

    base = scenario if isinstance(scenario, Scenario) else Scenario.from_file(scenario)
    if not isinstance(batch_size, int) or batch_size < 1:
        msg = f"argument `batch_size`: value `{batch_size!r}` must be an integer >= 1"
        raise ScenarioError(msg)
    batches = plan(base, grid or {}, seeds, controller, batch_size)
    folder = _out_folder(out)
    todo = [b for b in batches if folder is None or not (folder / b["name"]).exists()]
    frames = _compute(todo, folder, client, progress, len(batches)) if todo else {}
    if folder is not None:
        frames = {b["name"]: _read_parquet(folder / b["name"]) for b in batches}
    table = pd.concat([frames[b["name"]] for b in batches], ignore_index=True)
    order = [i for b in batches for i in b["rows"]]
    return table.set_axis(order).sort_index().reset_index(drop=True)


def _require(*modules: str) -> None:
    """Raises ModuleNotFoundError naming the extra to install when an optional module is missing."""
    import importlib.util

    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise ModuleNotFoundError(
            f"heavyhaul.sweep needs {', '.join(missing)}: pip install 'heavyhaul[sweep]'",
            name=missing[0],
        )


def plan(base: Scenario, grid: Dict[str, Sequence[Any]], seeds, controller, batch_size: int) -> List[dict]:
    """The batches of a sweep, each ``{"name", "scenario", "runs", "params"}``; every key and
    value is checked here, on the caller's side, so that a bad grid fails before any task."""
    grid = {key: _values(key, values) for key, values in grid.items()}
    seeds = _seeds(seeds, grid)
    if controller is not None and "controller" in grid:
        raise ScenarioError("argument `controller` and grid key `controller` both given; give one")
    scenario_keys = [k for k in grid if k not in RUN_KEYS]
    base_dict = base.to_dict()
    for key in grid:
        _check_key(base, base_dict, key, grid[key])
    fixed = {k: v for k, v in base.overrides.items() if v is not None}
    if controller is not None:
        fixed["controller"] = controller
    keys = list(grid) + (["seed"] if seeds is not None else [])
    axes = list(grid.values()) + ([seeds] if seeds is not None else [])
    groups: Dict[str, dict] = {}
    for row, values in enumerate(itertools.product(*axes)):
        params = dict(zip(keys, values))
        variant = {k: params[k] for k in scenario_keys}
        tag = json.dumps(variant, sort_keys=True)
        if tag not in groups:
            groups[tag] = {"scenario": _variant(base, base_dict, variant), "runs": [], "params": []}
        groups[tag]["runs"].append({**fixed, **{k: v for k, v in params.items() if k in RUN_KEYS}})
        groups[tag]["params"].append(params)
        groups[tag].setdefault("rows", []).append(row)
    return [b for g in groups.values() for b in _chunks(g, batch_size)]


def _values(key: str, values) -> list:
    if not isinstance(key, str):
        raise ScenarioError(f"grid key `{key!r}`: keys are strings")
    if isinstance(values, (str, bytes, dict)) or not hasattr(values, "__iter__"):
        raise ScenarioError(f"grid key `{key}`: value `{values!r}`: expected a list of values")
    out = [_plain(v) for v in values]
    if not out:
        raise ScenarioError(f"grid key `{key}`: the list of values is empty")
    return out


def _plain(v):
    """NumPy scalars as Python ones (for JSON, the batch names and the binding)."""
    return v.item() if hasattr(v, "item") and not isinstance(v, (list, dict)) else v


def _seeds(seeds, grid) -> Optional[list]:
    if seeds is None:
        return None
    if "seed" in grid:
        raise ScenarioError("argument `seeds` and grid key `seed` both given; give one")
    out = [_plain(s) for s in seeds]
    for s in out:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise ScenarioError(f"argument `seeds`: value `{s!r}` must be an integer >= 0")
    return out


def _check_key(base: Scenario, base_dict: dict, key: str, values: list) -> None:
    """Each value of one grid key on its own, so that a message names the key that is wrong."""
    if key in RUN_KEYS:
        for v in values:
            try:
                base.with_overrides(**{key: v})
            except (ScenarioError, TypeError, OverflowError) as e:
                raise ScenarioError(f"grid key `{key}`: value `{v!r}`: {e}") from None
        return
    if "." not in key:
        close = difflib.get_close_matches(key, RUN_KEYS, n=1)
        hint = f"did you mean `{close[0]}`? " if close else ""
        raise ScenarioError(
            f"grid key `{key}`: unknown key; {hint}allowed: {', '.join(RUN_KEYS)}, "
            "or a dotted scenario key such as `control.k_tube`"
        )
    for v in values:
        _variant(base, base_dict, {key: v}, what=f"grid key `{key}`")


def _variant(base: Scenario, base_dict: dict, settings: dict, what: Optional[str] = None) -> dict:
    """The scenario dict with dotted keys set, checked by building its Scenario."""
    d = copy.deepcopy(base_dict)
    for key, value in settings.items():
        _set(d, key, value)
    try:
        Scenario.from_dict(d).check_consistency()
    except ScenarioError as e:
        raise ScenarioError(f"{what or f'grid point {settings}'}: {e}") from None
    return d


def _set(d: dict, key: str, value) -> None:
    *sections, last = key.split(".")
    node = d
    for i, part in enumerate(sections):
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            where = ".".join(sections[: i + 1])
            raise ScenarioError(f"grid key `{key}`: `{where}` is a value, not a section")
        node = child
    node[last] = value


def _chunks(group: dict, size: int) -> List[dict]:
    """The variant's runs in batches of at most ``size``, batch j taking runs j, j + n, j + 2n …
    of the n batches."""
    out = []
    n = -(-len(group["runs"]) // size)
    for j in range(n):
        runs = group["runs"][j::n]
        params = group["params"][j::n]
        content = {
            "format": BATCH_FORMAT,
            "version": _heavyhaul.__version__,
            "scenario": group["scenario"],
            "runs": runs,
            "params": params,
        }
        digest = hashlib.sha256(json.dumps(content, sort_keys=True, default=str).encode()).hexdigest()
        name = f"batch-{digest[:24]}.parquet"
        rows = group["rows"][j::n]
        out.append({"name": name, "scenario": group["scenario"], "runs": runs, "params": params, "rows": rows})
    return out


def _out_folder(out) -> Optional[pathlib.Path]:
    if out is None:
        return None
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def run_batch(scenario: dict, runs: List[dict], params: List[dict], path: Optional[str] = None):
    """One task: the runs of one batch in Rust, as a DataFrame; written to ``path`` (Parquet,
    atomically) when given, in which case only the path is returned."""
    metrics = _heavyhaul.run_batch(Scenario.from_dict(scenario), runs)
    frame = _frame(params, metrics)
    if path is None:
        return frame
    import pyarrow as pa
    import pyarrow.parquet as pq

    tmp = f"{path}.tmp{os.getpid()}"
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), tmp)
    os.replace(tmp, path)
    return path


def _frame(params: List[dict], metrics: List[dict]):
    import pandas as pd

    rows = [{**p, **flatten(m)} for p, m in zip(params, metrics)]
    return pd.DataFrame.from_records(rows)


def flatten(metrics: dict, prefix: str = "") -> Dict[str, Any]:
    """metrics.json as one flat dict: nested keys joined by dots, followers as ``train_<n>``."""
    out: Dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}."))
        elif isinstance(value, list) and all(isinstance(v, dict) and "train" in v for v in value):
            for v in value:
                rest = {k: x for k, x in v.items() if k != "train"}
                out.update(flatten(rest, f"{prefix}train_{v['train']}."))
        elif isinstance(value, list):
            for i, v in enumerate(value):
                out[f"{name}.{i}"] = v
        else:
            out[name] = value
    return out


def _read_parquet(path: pathlib.Path):
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pandas()


@contextlib.contextmanager
def cluster(client, tasks: int):
    """``client``, or a local cluster's (one worker process per core, at most one per task: no
    idle processes for a small job) closed afterwards."""
    if client is not None:
        yield client
        return
    from distributed import Client, LocalCluster

    workers = min(os.cpu_count() or 1, tasks)
    own = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(own)
    try:
        yield client
    finally:
        client.close()
        own.close()


def _compute(batches: List[dict], folder, client, progress: bool, total: int) -> Dict[str, Any]:
    """Runs the batches on the client's cluster (or a local one, closed afterwards)."""
    with cluster(client, len(batches)) as client:
        paths = [None if folder is None else str(folder / b["name"]) for b in batches]
        futures = [
            client.submit(run_batch, b["scenario"], b["runs"], b["params"], path)
            for b, path in zip(batches, paths)
        ]
        if progress:
            _show_progress(futures, total)
        results = client.gather(futures)
    return {b["name"]: r for b, r in zip(batches, results)}


def _show_progress(futures, total: int) -> None:
    """A tqdm bar over the batches (those already written count as done), or Dask's own."""
    try:
        from tqdm.auto import tqdm
    except ImportError:
        from distributed import progress

        progress(futures)
        return
    from distributed import as_completed

    with tqdm(total=total, initial=total - len(futures), unit="batch", desc="heavyhaul.sweep") as bar:
        for _ in as_completed(futures):
            bar.update(1)
