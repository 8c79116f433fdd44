"""A campaign's results on disk: one Parquet file per finished chunk, and a manifest.

The output folder holds ``manifest.json`` (the SHA-256 of what decides the runs: the scenario,
the seed, the repetitions, the axes; the package version, the number of runs, the chunk size) and ``chunks/chunk-NNNNNN.parquet``, one file
per chunk of consecutive run ids. A chunk is written to a temporary name in the same folder,
flushed to disk and renamed: a file with a chunk's name is always complete, so a campaign
killed at any moment (SIGKILL included) has lost only the chunks it was computing, and
``--resume`` runs exactly those. Every run therefore ends up in the store exactly once.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .._core import __version__ as core_version
from .design import METRICS, Campaign, CampaignError

__all__ = ["Store", "MANIFEST", "FORMAT", "columns_schema"]

MANIFEST = "manifest.json"
LOCK = ".lock"
RERUN_FIGURE = re.compile(r"run_\d+\.png")
FORMAT = 1
"""The store's layout version (in the manifest)."""


def _column_type(values: tuple) -> str:
    if all(isinstance(v, bool) for v in values):
        return "bool"
    if all(isinstance(v, str) for v in values):
        return "string"
    if all(isinstance(v, int) for v in values):
        return "int64"
    return "float64"


def columns_schema(campaign: Campaign) -> Any:
    """The pyarrow schema of a campaign's rows: identity, axes, status, metrics."""
    import pyarrow as pa

    types = {"bool": pa.bool_(), "string": pa.string(), "int64": pa.int64(), "float64": pa.float64()}
    fields = [pa.field(n, pa.int64()) for n in ("run_id", "cell", "sea", "repetition")]
    fields += [pa.field("label", pa.string()), pa.field("seed", pa.int64())]
    fields += [pa.field(a.key, types[_column_type(a.values)] if a.values else pa.float64()) for a in campaign.axes]
    fields += [pa.field("status", pa.string()), pa.field("stop_reason", pa.string()), pa.field("final_time", pa.float64())]
    fields += [pa.field(m, pa.float64()) for m in METRICS]
    return pa.schema(fields)


class Store:
    """The output folder of one campaign. :meth:`open` creates it or, with ``resume``, checks
    that it belongs to this very campaign file and package version."""

    def __init__(self, folder: Path, campaign: Campaign, chunk_size: int):
        self.folder = folder
        self.campaign = campaign
        self.chunk_size = chunk_size
        self.chunks = folder / "chunks"

    @property
    def n_chunks(self) -> int:
        return -(-self.campaign.runs // self.chunk_size)

    def chunk_ids(self, k: int) -> range:
        return range(k * self.chunk_size, min((k + 1) * self.chunk_size, self.campaign.runs))

    def manifest(self) -> dict[str, Any]:
        c = self.campaign
        return {
            "format": FORMAT,
            "campaign": c.source,
            "identity_sha256": c.identity,
            "package_version": core_version,
            "runs": c.runs,
            "chunk_size": self.chunk_size,
            "labels": list(c.labels),
            "axes": {a.key: (list(a.values) if a.values else {"low": a.low, "high": a.high, "distribution": a.distribution}) for a in c.axes},
            "repetitions": c.repetitions,
            "seed": c.seed,
        }

    @classmethod
    def open(cls, folder: Path, campaign: Campaign, chunk_size: int, resume: bool) -> "Store":
        folder = Path(folder)
        path = folder / MANIFEST
        if path.is_file():
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as e:
                raise CampaignError(str(path), [f"the manifest cannot be read ({e}): this folder is not a campaign's output"]) from None
            size = old.get("chunk_size") if isinstance(old, dict) else None
            if isinstance(size, bool) or not isinstance(size, int) or size < 1:
                raise CampaignError(str(path), ["the manifest is damaged (no whole chunk_size): this folder's runs cannot be resumed"])
            if not resume:
                raise CampaignError(str(folder), [
                    f"already holds a campaign ({old.get('campaign')!r}, {MANIFEST}): add --resume to finish it, or choose another --out"
                ])
            store = cls(folder, campaign, size)
            store._check_same(old)
            return store
        if resume:
            raise CampaignError(str(folder), [f"there is nothing to resume: no {MANIFEST} in this folder (run without --resume to start)"])
        if folder.exists() and not folder.is_dir():
            raise CampaignError(str(folder), ["is a file: --out must be a folder for the campaign's store"])
        # A folder with only the figures of single reruns (--run ID --plot) may receive the campaign.
        if folder.exists() and any(not RERUN_FIGURE.fullmatch(f.name) for f in folder.iterdir()):
            raise CampaignError(str(folder), ["exists and is not an empty folder: choose a new --out for a campaign"])
        store = cls(folder, campaign, chunk_size)
        store.chunks.mkdir(parents=True, exist_ok=True)
        _write_atomic(path, (json.dumps(store.manifest(), indent=2) + "\n").encode())
        return store

    def _check_same(self, old: dict[str, Any]) -> None:
        new = self.manifest()
        problems = []
        if old.get("identity_sha256") != new["identity_sha256"]:
            problems.append(
                f"was made by {old.get('campaign')!r} (identity {str(old.get('identity_sha256'))[:12]}...), and "
                f"{new['campaign']!r} is {new['identity_sha256'][:12]}...: the campaign file changed what it runs (its "
                "scenario, seed, repetitions, pairing or axes), or it is another campaign's folder, so the stored runs "
                "would not match; start it in a new --out (limits and the scatter may change: they only decide the report)"
            )
        elif old.get("package_version") != new["package_version"]:
            problems.append(
                f"was made by offshore-crane {old.get('package_version')} and this is {new['package_version']}: results "
                "could differ; finish it with that version, or start again in a new --out"
            )
        elif old.get("format") != FORMAT or old.get("runs") != new["runs"]:
            problems.append(f"its manifest (format {old.get('format')}, {old.get('runs')} runs) does not match this campaign")
        if problems:
            raise CampaignError(str(self.folder), problems)

    def _path(self, k: int) -> Path:
        return self.chunks / f"chunk-{k:06d}.parquet"

    def lock(self) -> None:
        """Holds the folder for this process (an advisory lock, released when the process
        ends, killed or not): a second campaign process on the same folder is refused."""
        import fcntl

        self._lock = open(self.folder / LOCK, "a+")
        try:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            raise CampaignError(str(self.folder), ["is in use by another campaign process: wait for it to finish, or stop it"]) from None

    def done(self) -> set[int]:
        """The chunks already stored, each checked readable with the expected runs; leftovers
        of a killed write are removed (the lock makes them this campaign's own)."""
        import pyarrow.parquet as pq

        for tmp in self.chunks.glob(".*.tmp*"):
            tmp.unlink(missing_ok=True)
        done = set()
        for k in range(self.n_chunks):
            path = self._path(k)
            if not path.is_file():
                continue
            try:
                rows = pq.read_metadata(path).num_rows
            except Exception as e:  # pyarrow raises several kinds for a damaged file
                raise CampaignError(str(path), [
                    f"is damaged ({type(e).__name__}: {e}); chunks are written whole, so something else changed it: "
                    "delete the file and --resume runs its chunk again"
                ]) from None
            if rows != len(self.chunk_ids(k)):
                raise CampaignError(str(path), [f"holds {rows} runs, not the chunk's {len(self.chunk_ids(k))}: delete it and --resume"])
            done.add(k)
        return done

    def write(self, k: int, columns: dict[str, Any]) -> None:
        """Stores one finished chunk (all or nothing)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table(columns, schema=columns_schema(self.campaign))
        expected = np.asarray(self.chunk_ids(k), dtype=np.int64)
        got = table.column("run_id").to_numpy()
        if not np.array_equal(got, expected):
            raise RuntimeError(f"chunk {k} came back with runs {got[:3]}..., expected {expected[:3]}...")
        path = self._path(k)
        tmp = path.parent / f".{path.name}.tmp{os.getpid()}"
        pq.write_table(table, tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)

    def read(self) -> Any:
        """Every stored run, by run id, as a pandas DataFrame."""
        return read_results(self.folder)


def read_results(folder: Any) -> Any:
    """The runs stored in a campaign's output folder, sorted by run id (a pandas DataFrame)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = Path(folder)
    if not (folder / MANIFEST).is_file():
        raise CampaignError(str(folder), [f"is not a campaign's output folder (no {MANIFEST})"])
    files = sorted((folder / "chunks").glob("chunk-*.parquet"))
    if not files:
        raise CampaignError(str(folder), ["holds no finished runs yet"])
    table = pa.concat_tables([pq.read_table(f) for f in files])
    return table.to_pandas().sort_values("run_id", kind="stable").reset_index(drop=True)


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.parent / f".{path.name}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def chunk_size_for(campaign: Campaign, workers: int, chunk_size: Optional[int] = None) -> int:
    """Runs per chunk: the file's ``chunk_size``, or enough chunks for 8 per worker (so a lost
    or slow chunk is a small share of the work), at most 64 runs (a few seconds each, so a
    scheduler's overhead of milliseconds per task stays far below 10 %), rounded up to whole
    groups of [[run]]s (they share one sea)."""
    size = chunk_size or campaign.chunk_size
    if not size:
        size = min(64, max(1, -(-campaign.runs // (8 * max(workers, 1)))))
    group = len(campaign.labels)
    return max(group, -(-size // group) * group)
