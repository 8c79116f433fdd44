"""Running a campaign: chunks of runs on the local Rust batch or as Dask tasks.

A chunk is a range of consecutive run ids. :func:`run_chunk` builds the chunk's scenarios from
the campaign file (metrics only, ``record_every = 0``), runs them with
:func:`~offshore_crane.simulate_batch` and returns their rows: the metrics, never a
trajectory. Locally each of ``workers`` threads runs a chunk at a time on one core, as a Dask
worker's thread does (one chunk on every core if there are fewer chunks than threads); on Dask
each chunk is a task. Either way the rows of each chunk are written as it arrives, and both call
the same :func:`run_chunk`, so both give the same numbers.
"""

from __future__ import annotations

import math
import os
import uuid
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._core import InvalidInputError, StopRequest
from ..config import ScenarioError
from ..io.progress import Progress
from ..results import FINISHED
from ..runs import describe, simulate_batch
from .design import Campaign, CampaignError, load_campaign
from .store import Store, chunk_size_for, read_results

__all__ = ["run_campaign", "run_chunk", "CampaignRun"]


@dataclass(frozen=True)
class CampaignRun:
    """What :func:`run_campaign` did: the folder, how many runs it computed now and how many
    were already stored, by status the runs that did not complete, and the files of
    ``chunks/`` it set aside (each with why) before running their chunks again."""

    folder: Path
    campaign: Campaign = field(repr=False)
    computed: int
    resumed: int
    statuses: dict[str, int]
    set_aside: tuple[str, ...] = ()

    def results(self) -> Any:
        """Every run's row (a pandas DataFrame sorted by run id)."""
        return read_results(self.folder)


def run_chunk(
    campaign: Campaign, run_ids: range, threads: int | None = None, stop: StopRequest | None = None
) -> dict[str, Any]:
    """The rows of a chunk of runs, as columns. A run whose scenario cannot be built (a
    combination of axis values the single values did not reveal) is a row with status
    ``invalid`` and the reason; a run that diverges is a row with its status, time and reason.
    ``stop`` is handed to :func:`~offshore_crane.simulate_batch` (a chunk it stopped has runs
    with status ``stopped``, which a store must not keep)."""
    rows = [campaign.row(i) for i in run_ids]
    invalid: dict[int, str] = {}
    # Build the runs of one cell and repetition together (one load, one sea).
    scenarios = _build(campaign, list(run_ids), invalid)
    ok = [k for k in range(len(rows)) if k not in invalid]
    try:
        results = simulate_batch([scenarios[k] for k in ok], threads=threads, stop=stop) if ok else []
    except InvalidInputError:
        # A run that cannot start although its values passed the file's checks (a payload of
        # 1e300 kg makes the first mass matrix singular, a sensor bias puts theta past pi/2):
        # each such run is a row with its reason, and the others run.
        for k in ok:
            try:
                describe(scenarios[k])
            except InvalidInputError as e:
                invalid[k] = "cannot start: " + str(e).replace("\n", " ")
        ok = [k for k in ok if k not in invalid]
        results = simulate_batch([scenarios[k] for k in ok], threads=threads, stop=stop) if ok else []
    for k, r in zip(ok, results, strict=True):
        m = r.measures()
        rows[k].update(status=r.status, stop_reason=r.stop_reason, final_time=r.final_time, **m)
    for k, why in invalid.items():
        rows[k].update(
            status="invalid",
            stop_reason=why,
            final_time=math.nan,
            **dict.fromkeys(campaign.metric_names, math.nan),
        )
    return {name: [row[name] for row in rows] for name in rows[0]}


def _build(campaign: Campaign, run_ids: list[int], invalid: dict[int, str]) -> list[Any]:
    out: list[Any] = [None] * len(run_ids)
    k = 0
    group = len(campaign.labels)
    while k < len(run_ids):
        first = run_ids[k]
        same = [j for j in range(k, len(run_ids)) if run_ids[j] // group == first // group]
        try:
            for j, s in zip(same, campaign.scenarios([run_ids[j] for j in same]), strict=True):
                out[j] = s
        except ScenarioError:
            # Find which runs of the group cannot be built, each with its own reason.
            for j in same:
                try:
                    out[j] = campaign.scenario(run_ids[j], record_every=0)
                except ScenarioError as e:
                    invalid[j] = str(e).replace("\n", " ")
        k = same[-1] + 1
    return out


def run_campaign(
    campaign: Campaign | str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    client: Any = None,
    resume: bool = False,
    chunk_size: int | None = None,
    progress: bool | None = None,
    on_chunk: Callable[[int], None] | None = None,
) -> CampaignRun:
    """Runs a campaign (a :class:`Campaign` or the path of its file) into the folder ``out``.

    Parameters
    ----------
    workers : int, optional
        Local threads (default: every core). Ignored with a ``client``.
    client : dask.distributed.Client, optional
        Run the chunks as tasks on this Dask cluster; its workers need the package installed
        (and any file the campaign names, at the same path). A worker lost mid-chunk costs
        only its chunk, which Dask runs again.
    resume : bool
        Continue a campaign in ``out``: runs only the chunks not yet stored. Refused if ``out``
        holds another campaign, a changed campaign file or another package version's results.
    chunk_size : int, optional
        Runs per chunk, rounded up to whole groups of ``[[run]]``s (default: the file's
        ``campaign.chunk_size``; 0 there, or none, for enough chunks for 8 per worker, at most
        64 runs).
    progress : bool, optional
        A progress bar (runs done, runs per second, ETA); default: only on a terminal.
    on_chunk : callable, optional
        Called with each chunk's index after it is stored.

    Raises
    ------
    CampaignError
        A bad campaign file or output folder (nothing has run).
    KeyboardInterrupt
        On Ctrl-C: the chunks stored so far stay, and ``resume=True`` runs the rest.

    With ``resume``, a chunk file that does not verify (damaged, changed, another campaign's,
    or at another chunk's place) and any other file in ``chunks/`` is moved to ``out/set-aside/``
    and its chunk runs again (``CampaignRun.set_aside`` lists them).
    """
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1
    ):
        raise ScenarioError(
            campaign.source, [f"workers = {workers!r} is not allowed: must be an integer >= 1"]
        )
    n_workers = _cluster_size(client) if client is not None else (workers or os.cpu_count() or 1)
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or not 1 <= chunk_size <= 100_000
    ):
        raise CampaignError(
            campaign.source,
            [f"chunk_size = {chunk_size!r} is not allowed: must be an integer from 1 to 100000"],
        )
    store = Store.open(Path(out), campaign, chunk_size_for(campaign, n_workers, chunk_size), resume)
    try:
        return _run_stored(campaign, store, workers, client, progress, on_chunk)
    finally:
        store.unlock()  # the folder is free again when this returns or raises, not at exit


def _run_stored(
    campaign: Campaign,
    store: Store,
    workers: int | None,
    client: Any,
    progress: bool | None,
    on_chunk: Callable[[int], None] | None,
) -> CampaignRun:
    done = store.done()
    todo = [k for k in range(store.n_chunks) if k not in done]
    already = sum(len(store.chunk_ids(k)) for k in done)
    bar = Progress(campaign.runs, "run", Path(campaign.source).stem, progress, initial=already)
    computed = 0
    try:
        if client is None:
            computed = _run_local(campaign, store, todo, workers or os.cpu_count() or 1, bar, on_chunk)
        else:
            computed = _run_dask(client, campaign, store, todo, bar, on_chunk)
    finally:
        bar.close()
    statuses: dict[str, int] = {}
    for status in read_results(store.folder)["status"]:
        if status not in FINISHED:
            statuses[status] = statuses.get(status, 0) + 1
    return CampaignRun(store.folder, campaign, computed, already, statuses, tuple(store.set_aside))


def _run_local(
    campaign: Campaign,
    store: Store,
    todo: list[int],
    workers: int,
    bar: Any,
    on_chunk: Callable[[int], None] | None,
) -> int:
    """The chunks on ``workers`` threads, a chunk at a time each, its runs on one core: while
    one thread builds its chunk's scenarios in Python, the others' runs go on in Rust (one batch
    on every core, chunk after chunk, left all but one core idle while each chunk was built,
    and every batch waited for its last thread). Fewer chunks than threads run one after the
    other, each on every core. Ctrl-C reaches the main thread, which waits here: it stops the
    chunks running (their rows are not kept), drops those not started, and keeps every chunk
    already stored."""
    computed = 0

    def store_chunk(k: int, columns: dict[str, Any]) -> None:
        nonlocal computed
        store.write(k, columns)
        computed += len(store.chunk_ids(k))
        bar.update(len(store.chunk_ids(k)))
        if on_chunk:
            on_chunk(k)

    # More threads than cores cannot help (the batch caps its own threads at them).
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    threads = min(workers, max(cores, 1))
    if threads == 1 or len(todo) < threads:
        for k in todo:
            store_chunk(k, run_chunk(campaign, store.chunk_ids(k), threads=workers))
        return computed
    stop = StopRequest()

    def chunk_unless_stopped(k: int) -> dict[str, Any] | None:
        if stop.is_set():
            return None
        columns = run_chunk(campaign, store.chunk_ids(k), threads=1, stop=stop)
        # Set during the batch, the request stopped some of its runs: the chunk is not whole.
        return None if stop.is_set() else columns

    pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="offshore-crane-campaign")
    futures: dict[Future[dict[str, Any] | None], int] = {}
    try:
        for k in todo:
            futures[pool.submit(chunk_unless_stopped, k)] = k
        while futures:
            # A timeout, so that Ctrl-C is seen between waits wherever a lock's wait is not
            # interruptible; each chunk's rows are dropped once stored (memory stays flat).
            done, _ = wait(futures, timeout=0.2, return_when=FIRST_COMPLETED)
            for future in done:
                k = futures.pop(future)
                columns = future.result()
                if columns is not None:
                    store_chunk(k, columns)
    finally:
        # Normally every chunk is done; after Ctrl-C or a chunk's error, those running stop
        # (within about a thousand steps) and those waiting are dropped before the threads join.
        stop.set()
        pool.shutdown(wait=True, cancel_futures=True)
    return computed


def _cluster_size(client: Any) -> int:
    try:
        threads: int = max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))
        return threads
    except Exception:
        return 1


def _run_dask(
    client: Any,
    campaign: Campaign,
    store: Store,
    todo: list[int],
    bar: Any,
    on_chunk: Callable[[int], None] | None,
) -> int:
    from distributed import as_completed

    shared = client.scatter(campaign, broadcast=True)
    # One thread per task: a Dask worker runs as many tasks as it has threads. The keys name the
    # campaign and the chunk (readable in the dashboard) and this call (two calls never share).
    token = uuid.uuid4().hex[:8]
    futures = {
        client.submit(
            run_chunk,
            shared,
            store.chunk_ids(k),
            1,
            key=f"offshore-crane-{campaign.identity[:12]}-{token}-{k}",
            pure=False,
        ): k
        for k in todo
    }
    computed = 0
    try:
        for future in as_completed(futures):
            k = futures[future]
            store.write(k, future.result())
            computed += len(store.chunk_ids(k))
            bar.update(len(store.chunk_ids(k)))
            if on_chunk:
                on_chunk(k)
    finally:
        client.cancel(list(futures))
    return computed
