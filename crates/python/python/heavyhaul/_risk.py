"""Rare-event risk on Dask: the shards of ``heavyhaul.risk`` (independent estimates, each with
a seed of its own) as Dask tasks, merged into one estimate as ``heavyhaul merge-risk`` does."""

from __future__ import annotations

from typing import Optional

from . import _heavyhaul
from ._heavyhaul import Scenario, ScenarioError
from ._sweep import _require, cluster


def risk_on_dask(scenario, event: str, shards: int, client=None, **kwargs) -> dict:
    """``shards`` independent estimates of ``heavyhaul.risk(scenario, event, **kwargs)`` on the
    client's cluster (None: a local one, closed afterwards), merged into one: the content of
    ``risk.json`` as a dict. ``scenario`` is a ``Scenario`` or a path."""
    _require("distributed")
    if not isinstance(shards, int) or isinstance(shards, bool) or shards < 1:
        raise ScenarioError(f"argument `shards`: value `{shards!r}` must be an integer >= 1")
    if "shard" in kwargs:
        raise ScenarioError("argument `shard`: risk_on_dask makes the shards itself")
    base = scenario if isinstance(scenario, Scenario) else Scenario.from_file(scenario)
    plain = base.to_dict()
    with cluster(client, shards) as client:
        futures = [
            client.submit(_shard, plain, event, f"{k}/{shards}", kwargs, pure=False)
            for k in range(1, shards + 1)
        ]
        parts = client.gather(futures)
    return parts[0] if shards == 1 else _heavyhaul.merge_risk(parts)


def _shard(scenario: dict, event: str, shard: str, kwargs: Optional[dict]) -> dict:
    """One task: shard ``shard`` of the estimate, in Rust."""
    return _heavyhaul.risk(Scenario.from_dict(scenario), event, shard=shard, **(kwargs or {}))
