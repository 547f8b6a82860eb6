"""Sweeps on Ray (``pip install "./python[ray]"``): every combination is one Ray task, and the
rows are gathered in index order, so the result equals :func:`armlab.sweep`'s byte for byte.

Each task runs shard i of N = the number of combinations (``armlab sweep --shard i/N``) and the
parts are joined by the same merge as ``armlab sweep --merge``. On a multi-machine cluster the
scene file and the URDFs it names must exist at the same path on every node.
"""

from __future__ import annotations

import os
from typing import Any, Iterable, Mapping, Optional, Union

from . import ArmlabError, SweepResult, _keys_of, _set_args, _vary_specs
from . import _armlab


def _run_combination(
    cwd: str, scene: str, specs: list, plant: Optional[str], sets: list, i: int, n: int
):
    """One Ray task: combination i of n, as a one-row shard (CSV text, sidecar JSON). It runs
    in the driver's folder where that exists, so that a relative scene path and the messages
    that name it read as in the local sweep."""
    if os.path.isdir(cwd):
        os.chdir(cwd)
    return _armlab.sweep_csv(scene, specs, 1, plant, sets, (i, n))


def sweep(
    scene: Union[str, "os.PathLike[str]"],
    vary: Union[Mapping[str, Any], Iterable[str]],
    address: Optional[str] = None,
    plant: Optional[str] = None,
    set: Union[Mapping[str, Any], Iterable[str], None] = None,
) -> SweepResult:
    """Runs the sweep :func:`armlab.sweep` runs, one Ray task per combination.

    Connects to the cluster at ``address`` (``ray.init(address=...)``) unless Ray is already
    initialised; with neither, starts a local Ray. Bad input (a key or value the scene refuses
    for every combination, a bad ``vary``) raises :class:`armlab.InputError` before any task
    starts; a combination that fails is a row with its error, as in the local sweep."""
    import ray

    specs = _vary_specs(vary)
    sets = _set_args(set)
    n = _armlab.combinations(specs)
    path = os.fspath(scene)
    if not ray.is_initialized():
        ray.init(address=address)
    task = ray.remote(num_cpus=1)(_run_combination)
    futures = [task.remote(os.getcwd(), path, specs, plant, sets, i, n) for i in range(n)]
    try:
        # In the order of `futures`, whatever the order the tasks finished in.
        parts = ray.get(futures)
    except ray.exceptions.RayTaskError as e:
        # A sweep that cannot run at all (unreadable scene, ...): armlab's own exception.
        if isinstance(getattr(e, "cause", None), ArmlabError):
            raise e.cause from None
        raise
    csv = _armlab.merge_csv(
        [(f"combination {i}", text, sidecar) for i, (text, sidecar) in enumerate(parts)]
    )
    return SweepResult(csv, _keys_of(specs))
