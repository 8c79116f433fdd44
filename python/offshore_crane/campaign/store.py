"""A campaign's results on disk: one Parquet file per finished chunk, and a manifest.

The output folder holds ``manifest.json`` (the SHA-256 of what decides the runs: the scenario,
the seed, the axes; the repetitions, the package version, the number of runs, the chunk size)
and ``chunks/chunk-NNNNNN.parquet``, one file per chunk of consecutive run ids. A chunk is
written to a temporary name in the same folder, flushed to disk and renamed: a file with a
chunk's name is always complete, so a campaign killed at any moment (SIGKILL included) has lost
only the chunks it was computing, and ``--resume`` runs exactly those. Every run therefore ends
up in the store exactly once.

The store trusts nothing it did not write. Each chunk carries in its own Parquet metadata the
campaign's identity, its index, its run range and a SHA-256 of its contents (every column's
name, type and values); a chunk is used only if all of them match where it lies and its schema
is the campaign's. Only the names ``chunk-NNNNNN.parquet`` of the manifest's chunks are read.
Anything else in ``chunks/`` (a copy, a chunk of another campaign or another seed, a file moved
over another, a rewritten or bit-flipped one) is named and refused; ``--resume`` moves it to
``set-aside/`` and runs its chunk again.

A campaign resumed with another number of repetitions than its store holds keeps every run
both have (run ids are repetition-major, so the first repetitions' runs have the same ids): the
manifest takes the new number at once. With more, only the new runs are computed, with the
smaller campaign's last chunk if it was short (its range is now longer: it is set aside and run
again whole). With fewer (back from an extension typed too large, say), the chunks of the
repetitions beyond are set aside, never deleted. The store keeps the chunk size it was started
with, whatever the file says now.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import time
from pathlib import Path
from typing import IO, Any

import numpy as np

from .._core import __version__ as core_version
from ..landing import LANDING_METRIC_UNITS
from ..results import METRIC_UNITS
from .design import Campaign, CampaignError

__all__ = ["Store", "MANIFEST", "FORMAT", "columns_schema"]

MANIFEST = "manifest.json"
LOCK = ".lock"
SET_ASIDE = "set-aside"
RERUN_FIGURE = re.compile(r"run_\d+\.(png|csv)")
"""What ``campaign --run ID --plot`` writes into a campaign's folder: its figure and its data."""
CHUNK_NAME = re.compile(r"chunk-(\d{6})\.parquet")
TEMPORARY = re.compile(r"\..+\.tmp\d+")
FORMAT = 3
"""The store's layout version (in the manifest): 2 since chunks carry their identity and checksum,
3 since run ids are repetition-major (a run's id changed; a format 2 store is not resumed)."""
READABLE_FORMATS = (2, 3)
"""The formats :func:`read_results` reads: a row holds its own cell and repetition, so a format 2
store's rows read as they were written; only resuming needs the ids' order."""
# The keys of a chunk's own Parquet metadata.
_KEY = "offshore_crane."


def _column_type(values: tuple[Any, ...]) -> str:
    if all(isinstance(v, bool) for v in values):
        return "bool"
    if all(isinstance(v, str) for v in values):
        return "string"
    if all(isinstance(v, int) for v in values):
        return "int64"
    return "float64"


def columns_schema(campaign: Campaign) -> Any:
    """The pyarrow schema of a campaign's rows: identity, axes, status, metrics (and a
    landing's, with a [transfer])."""
    import pyarrow as pa

    types = {"bool": pa.bool_(), "string": pa.string(), "int64": pa.int64(), "float64": pa.float64()}
    fields = [pa.field(n, pa.int64()) for n in ("run_id", "cell", "sea", "repetition")]
    fields += [pa.field("label", pa.string()), pa.field("seed", pa.int64())]
    fields += [
        pa.field(a.key, types[_column_type(a.values)] if a.values else pa.float64()) for a in campaign.axes
    ]
    fields += [
        pa.field("status", pa.string()),
        pa.field("stop_reason", pa.string()),
        pa.field("final_time", pa.float64(), metadata={"unit": "s"}),
    ]
    # Each metric's unit in its field's metadata (read by pyarrow, Polars, DuckDB, ...).
    units = {**METRIC_UNITS, **LANDING_METRIC_UNITS}
    fields += [pa.field(m, pa.float64(), metadata={"unit": units[m]}) for m in campaign.metric_names]
    return pa.schema(fields)


class Store:
    """The output folder of one campaign. :meth:`open` creates it or, with ``resume``, checks
    that it belongs to this very campaign file and package version."""

    def __init__(self, folder: Path, campaign: Campaign, chunk_size: int):
        self.folder = folder
        self.campaign = campaign
        self.chunk_size = chunk_size
        self.chunks = folder / "chunks"
        self._lock: IO[str] | None = None
        self.set_aside: list[str] = []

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
            "axes": {
                a.key: (
                    list(a.values)
                    if a.values
                    else {"low": a.low, "high": a.high, "distribution": a.distribution}
                )
                for a in c.axes
            },
            "repetitions": c.repetitions,
            "seed": c.seed,
        }

    @classmethod
    def open(cls, folder: Path, campaign: Campaign, chunk_size: int, resume: bool) -> Store:
        folder = Path(folder)
        path = folder / MANIFEST
        if path.is_file():
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError, RecursionError) as e:
                raise CampaignError(
                    str(path),
                    [
                        f"the manifest cannot be read ({type(e).__name__}: {e}): this folder is not a campaign's output"
                    ],
                ) from None
            size = old.get("chunk_size") if isinstance(old, dict) else None
            if isinstance(size, bool) or not isinstance(size, int) or size < 1:
                raise CampaignError(
                    str(path),
                    ["the manifest is damaged (no whole chunk_size): this folder's runs cannot be resumed"],
                )
            if not resume:
                raise CampaignError(
                    str(folder),
                    [
                        f"already holds a campaign ({old.get('campaign')!r}, {MANIFEST}): add --resume (resume=True in Python) to finish it, or choose another output folder"
                    ],
                )
            store = cls(folder, campaign, size)
            store.lock()
            store._check_same(old)
            if old.get("repetitions") != campaign.repetitions:
                # Another number of repetitions: the runs both have keep their ids (done() sets
                # aside what no longer fits).
                _write_atomic(path, (json.dumps(store.manifest(), indent=2) + "\n").encode())
            return store
        # A start killed before its manifest was renamed into place stored nothing: its folder
        # is as good as empty, for a start and for --resume alike.
        unfinished = _unfinished_start(folder)
        if resume and not unfinished:
            raise CampaignError(
                str(folder),
                [f"there is nothing to resume: no {MANIFEST} in this folder (run without --resume to start)"],
            )
        if folder.exists() and not folder.is_dir():
            raise CampaignError(str(folder), ["is a file: --out must be a folder for the campaign's store"])
        if not unfinished and not _empty(folder):
            raise CampaignError(
                str(folder), ["exists and is not an empty folder: choose a new --out for a campaign"]
            )
        folder.mkdir(parents=True, exist_ok=True)
        store = cls(folder, campaign, chunk_size)
        # Locked before anything is cleared or created: a second start meanwhile is refused
        # ("in use"), and what it saw is looked at again under the lock.
        store.lock()
        if _unfinished_start(folder):
            for leftover in folder.iterdir():
                if leftover.name == LOCK:
                    continue
                if leftover.is_dir():
                    leftover.rmdir()
                else:
                    leftover.unlink()
        elif not _empty(folder):
            raise CampaignError(
                str(folder), ["exists and is not an empty folder: choose a new --out for a campaign"]
            )
        store.chunks.mkdir(exist_ok=True)
        _write_atomic(path, (json.dumps(store.manifest(), indent=2) + "\n").encode())
        return store

    def _check_same(self, old: dict[str, Any]) -> None:
        new = self.manifest()
        problems = []
        # The format first: an earlier format's identity was computed otherwise (format 2's
        # included the repetitions), so its mismatch would blame the campaign file.
        if old.get("format") != FORMAT:
            problems.append(
                f"its manifest has format = {old.get('format')!r}: this version stores format {FORMAT} (chunks that "
                "carry their identity and checksum, run ids repetition-major); finish it with the version that "
                "started it, or start again in a new --out"
            )
        elif old.get("identity_sha256") != new["identity_sha256"]:
            changed = [
                f"{key} {old.get(key)!r} -> {new[key]!r}"
                for key in ("seed", "labels", "axes")
                if key in old and old[key] != new[key]
            ]
            problems.append(
                f"was made by {old.get('campaign')!r} (identity {str(old.get('identity_sha256'))[:12]}...), and "
                f"{new['campaign']!r} is {new['identity_sha256'][:12]}...: the campaign file changed what it runs "
                f"({'; '.join(changed) if changed else 'its scenario, seed, pairing or axes'}), or it is another "
                "campaign's folder, so the stored runs would not match; start it in a new --out (limits and the "
                "scatter may change: they only decide the report, and so may the repetitions: the runs both have "
                "are kept)"
            )
        elif old.get("package_version") != new["package_version"]:
            problems.append(
                f"was made by offshore-crane {old.get('package_version')} and this is {new['package_version']}: results "
                "could differ; finish it with that version, or start again in a new --out"
            )
        else:
            damaged = [
                f"{key} = {old.get(key)!r}: must be a whole number >= 1"
                for key in ("repetitions", "runs")
                if _whole(old.get(key)) is None
            ]
            if damaged:
                problems += [*damaged, "the manifest is damaged: this folder's runs cannot be resumed"]
            elif old["runs"] * new["repetitions"] != new["runs"] * old["repetitions"]:
                problems.append(
                    f"its manifest has runs = {old['runs']} for {old['repetitions']} repetitions, and this campaign "
                    f"{new['runs']} for {new['repetitions']}: it does not match"
                )
        if problems:
            raise CampaignError(str(self.folder), problems)

    def _path(self, k: int) -> Path:
        return self.chunks / f"chunk-{k:06d}.parquet"

    def lock(self) -> None:
        """Holds the folder for this process (an advisory lock, released when the process
        ends, killed or not): a second campaign process on the same folder is refused."""
        import fcntl

        if self._lock is not None and not self._lock.closed:
            return  # this process holds it already
        try:
            # O_NOFOLLOW: a symbolic link planted as the lock is refused, not followed out.
            fd = os.open(self.folder / LOCK, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as e:
            raise CampaignError(
                str(self.folder / LOCK),
                [f"cannot be opened as the store's lock ({e.strerror or e}): move it away"],
            ) from None
        self._lock = os.fdopen(fd, "a+")
        try:
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            raise CampaignError(
                str(self.folder), ["is in use by another campaign process: wait for it to finish, or stop it"]
            ) from None

    def unlock(self) -> None:
        """Releases the folder (run_campaign does when it returns or raises)."""
        if self._lock is not None:
            self._lock.close()

    def done(self) -> set[int]:
        """The chunks already stored, each verified (:func:`verify_chunk`). Leftovers of a
        killed write are removed (the lock makes them this campaign's own); a chunk that does
        not verify and any file that is no chunk of this campaign are moved to ``set-aside/``
        (listed in :attr:`set_aside`) and their chunks run again."""
        self.set_aside = []
        if self.chunks.is_symlink() or not self.chunks.is_dir():
            raise CampaignError(
                str(self.chunks),
                ["is not the store's own folder (a symbolic link, a file or missing): move it away"],
            )
        for tmp in self.chunks.glob(".*.tmp*"):
            if TEMPORARY.fullmatch(tmp.name) and tmp.is_file() and not tmp.is_symlink():
                tmp.unlink(missing_ok=True)
        done = set()
        schema = self.schema
        for entry in sorted(self.chunks.iterdir()):
            k = _chunk_index(entry.name, self.n_chunks)
            if k is None:
                problem: str | None = (
                    f"holds runs beyond this campaign's {self.campaign.runs} (fewer repetitions than the store had)"
                    if CHUNK_NAME.fullmatch(entry.name)
                    else "is not a chunk of this campaign"
                )
            else:
                problem = verify_chunk(entry, self.campaign.identity, k, self.chunk_ids(k), schema)[1]
            if problem is None and k is not None:
                done.add(k)
            else:
                self.set_aside.append(f"{entry.name}: {problem}")
                self._set_aside(entry)
        return done

    def _set_aside(self, entry: Path) -> None:
        folder = self.folder / SET_ASIDE
        if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
            raise CampaignError(
                str(folder), ["is not a folder of the store's own (a symbolic link or a file): move it away"]
            )
        folder.mkdir(exist_ok=True)
        target = folder / f"{entry.name}.{time.strftime('%Y%m%dT%H%M%S')}"
        n = 0
        while target.exists() or target.is_symlink():
            n += 1
            target = folder / f"{entry.name}.{time.strftime('%Y%m%dT%H%M%S')}.{n}"
        os.replace(entry, target)

    @property
    def schema(self) -> Any:
        return columns_schema(self.campaign)

    def write(self, k: int, columns: dict[str, Any]) -> None:
        """Stores one finished chunk (all or nothing), with its identity and checksum."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table(columns, schema=self.schema)
        expected = np.asarray(self.chunk_ids(k), dtype=np.int64)
        got = table.column("run_id").to_numpy()
        if not np.array_equal(got, expected):
            raise RuntimeError(f"chunk {k} came back with runs {got[:3]}..., expected {expected[:3]}...")
        ids = self.chunk_ids(k)
        table = table.replace_schema_metadata(
            {
                _KEY + "campaign_sha256": self.campaign.identity,
                _KEY + "chunk": str(k),
                _KEY + "runs": f"{ids.start}-{ids.stop - 1}",
                _KEY + "package_version": core_version,
                _KEY + "content_sha256": content_digest(table),
            }
        )
        path = self._path(k)
        tmp = path.parent / f".{path.name}.tmp{os.getpid()}"
        try:
            pq.write_table(table, tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
            os.replace(tmp, path)
            _fsync_dir(path.parent)
        except OSError as e:
            tmp.unlink(missing_ok=True)
            stored = len([p for p in self.chunks.iterdir() if CHUNK_NAME.fullmatch(p.name)])
            raise CampaignError(
                str(path),
                [
                    f"cannot be written ({e.strerror or e}); {stored} of {self.n_chunks} chunks are stored: free space and --resume"
                ],
            ) from None

    def read(self) -> Any:
        """Every stored run, by run id, as a pandas DataFrame."""
        return read_results(self.folder)


def _empty(folder: Path) -> bool:
    """Whether ``folder`` is missing or holds nothing but the lock and figures of single reruns
    (``--run ID --plot``), which may receive the campaign."""
    if not folder.exists():
        return True
    return all(entry.name == LOCK or RERUN_FIGURE.fullmatch(entry.name) for entry in folder.iterdir())


def _unfinished_start(folder: Path) -> bool:
    """Whether ``folder`` holds only what a start leaves before its manifest is in place: an
    empty ``chunks/``, the lock, temporary manifests."""
    if folder.is_symlink() or not folder.is_dir():
        return False
    entries = list(folder.iterdir())
    for entry in entries:
        if entry.name == "chunks" and entry.is_dir() and not entry.is_symlink() and not any(entry.iterdir()):
            continue
        if entry.name == LOCK and entry.is_file() and not entry.is_symlink():
            continue
        if entry.name.startswith(f".{MANIFEST}.tmp") and entry.is_file() and not entry.is_symlink():
            continue
        return False
    return bool(entries)


def _whole(value: Any) -> int | None:
    """A manifest's count, if it is a whole number >= 1 (JSON's true is not)."""
    return value if isinstance(value, int) and not isinstance(value, bool) and value >= 1 else None


def _chunk_index(name: str, n_chunks: int) -> int | None:
    """The chunk index of a file name of the store, or None if it names no chunk 0..n-1."""
    match = CHUNK_NAME.fullmatch(name)
    if match is None or int(match.group(1)) >= n_chunks:
        return None
    return int(match.group(1))


def content_digest(table: Any) -> str:
    """SHA-256 of a table's contents: each column's name, type and values (floats by their
    bits, NaN and infinities included; strings as UTF-8 with their lengths), without metadata."""
    import pyarrow as pa
    import pyarrow.compute as pc

    h = hashlib.sha256()
    for field, column in zip(table.schema, table.columns, strict=True):
        h.update(f"{len(field.name)}:{field.name}:{field.type}:{len(column)}:{column.null_count}\n".encode())
        if pa.types.is_string(field.type):
            for v in column.to_pylist():
                data = b"\xff" if v is None else v.encode("utf-8")
                h.update(len(data).to_bytes(8, "little") + data)
        else:
            if column.null_count:  # which are null, then the values with nulls as zero
                h.update(np.asarray(pc.is_null(column).to_numpy(zero_copy_only=False), dtype=bool).tobytes())
                column = pc.fill_null(
                    column, pa.scalar(0, type=field.type) if not pa.types.is_boolean(field.type) else False
                )
            h.update(np.ascontiguousarray(column.to_numpy(zero_copy_only=False)).tobytes())
    return h.hexdigest()


def verify_chunk(path: Path, identity: str, k: int, ids: range, schema: Any = None) -> tuple[Any, str | None]:
    """Reads the chunk file ``path`` expected to be chunk ``k`` (runs ``ids``) of the campaign
    of ``identity``, with ``schema`` if given (the checksum covers the columns' names and types
    in any case): the table and None, or None and what is wrong with it."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if path.is_symlink() or not path.is_file():
        return None, "is not a regular file"
    try:
        table = pq.read_table(path)
    except Exception as e:  # pyarrow raises several kinds for a damaged file
        return None, f"is damaged ({type(e).__name__}: {e})"
    try:
        return _verify_table(table, identity, k, ids, schema)
    except (UnicodeDecodeError, ValueError, KeyError, pa.ArrowException) as e:
        # A flipped bit in a column's name reads but cannot be decoded (found by the bit-flip
        # property test: UnicodeDecodeError from the schema's names).
        return None, f"is damaged ({type(e).__name__}: {e})"


def _verify_table(table: Any, identity: str, k: int, ids: range, schema: Any) -> tuple[Any, str | None]:
    """:func:`verify_chunk`'s checks of a table that was read."""
    meta = {
        key.decode("utf-8", "replace"): value.decode("utf-8", "replace")
        for key, value in (table.schema.metadata or {}).items()
    }
    if meta.get(_KEY + "campaign_sha256") != identity:
        return None, "belongs to another campaign (or another seed, axes or scenario): its identity differs"
    if meta.get(_KEY + "chunk") != str(k):
        return (
            None,
            f"is chunk {meta.get(_KEY + 'chunk')} (runs {meta.get(_KEY + 'runs')}), not chunk {k} (runs {ids.start}-{ids.stop - 1})",
        )
    if meta.get(_KEY + "runs") != f"{ids.start}-{ids.stop - 1}":
        # The same campaign and chunk, another range: the campaign's last chunk when it had
        # another number of repetitions.
        return (
            None,
            (
                f"holds runs {meta.get(_KEY + 'runs')}, chunk {k} when this campaign had another number of "
                f"repetitions; it is now runs {ids.start}-{ids.stop - 1}: run again whole"
            ),
        )
    if meta.get(_KEY + "package_version") != core_version:
        return None, f"was written by offshore-crane {meta.get(_KEY + 'package_version')}, not {core_version}"
    table = table.replace_schema_metadata(None)
    if schema is not None and not table.schema.equals(schema):
        ours = {f.name: str(f.type) for f in schema}
        theirs = {f.name: str(f.type) for f in table.schema}
        differ = sorted(
            (set(ours) ^ set(theirs)) | {n for n in set(ours) & set(theirs) if ours[n] != theirs[n]}
        )
        return (
            None,
            f"has other columns or types than this campaign's rows ({', '.join(differ) or 'their order'})",
        )
    if meta.get(_KEY + "content_sha256") != content_digest(table):
        return None, "was changed after it was written: its contents do not match its checksum"
    if table.num_rows != len(ids) or table.column("run_id").to_pylist() != list(ids):
        return None, f"does not hold runs {ids.start} to {ids.stop - 1} in order"
    return table, None


def read_results(folder: Any) -> Any:
    """The runs stored in a campaign's output folder, sorted by run id (a pandas DataFrame).

    Every chunk is verified (:func:`verify_chunk`) against the folder's manifest; a chunk that
    does not verify, and any other file in ``chunks/``, is named and refused (``--resume`` sets
    them aside and runs their chunks again)."""
    import pyarrow as pa

    folder = Path(folder)
    manifest = _read_manifest(folder)
    runs, size, identity = manifest["runs"], manifest["chunk_size"], manifest["identity_sha256"]
    n_chunks = -(-runs // size)
    problems = []
    tables = []
    chunks = folder / "chunks"
    entries = sorted(chunks.iterdir()) if chunks.is_dir() and not chunks.is_symlink() else []
    if chunks.is_symlink():
        problems.append(f"{chunks}: is a symbolic link; the store reads only its own folder")
    for entry in entries:
        if TEMPORARY.fullmatch(entry.name):
            continue  # a chunk being written, or left by a killed write
        k = _chunk_index(entry.name, n_chunks)
        if k is None:
            problems.append(f"{entry}: is not a chunk of this campaign")
            continue
        table, problem = verify_chunk(entry, identity, k, range(k * size, min((k + 1) * size, runs)))
        if problem:
            problems.append(f"{entry}: {problem}")
        else:
            tables.append(table)
    if problems:
        raise CampaignError(
            str(folder), [*problems, "--resume moves these to set-aside/ and runs their chunks again"]
        )
    if not tables:
        raise CampaignError(str(folder), ["holds no finished runs yet"])
    try:
        table = pa.concat_tables(tables)
    except pa.ArrowInvalid as e:
        raise CampaignError(
            str(folder),
            [f"its chunks have different columns ({e}): they were not all written by one campaign"],
        ) from None
    return table.to_pandas().sort_values("run_id", kind="stable").reset_index(drop=True)


def _read_manifest(folder: Path) -> dict[str, Any]:
    path = folder / MANIFEST
    if not path.is_file():
        raise CampaignError(str(folder), [f"is not a campaign's output folder (no {MANIFEST})"])
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as e:
        raise CampaignError(
            str(path), [f"cannot be read ({type(e).__name__}: {e}): this folder is not a campaign's output"]
        ) from None
    if not isinstance(manifest, dict):
        raise CampaignError(str(path), [f"holds a {type(manifest).__name__}, not a manifest (a JSON object)"])
    if manifest.get("format") not in READABLE_FORMATS:
        raise CampaignError(
            str(path),
            [
                (
                    f"format = {manifest.get('format')!r}: this version reads store formats "
                    f"{' and '.join(map(str, READABLE_FORMATS))} (chunks that carry their identity and checksum); read it "
                    "with the version that wrote it, or run the campaign again in a new --out"
                )
            ],
        )
    problems = [
        f"{k} = {manifest.get(k)!r}: must be a whole number >= 1"
        for k in ("runs", "chunk_size")
        if isinstance(manifest.get(k), bool) or not isinstance(manifest.get(k), int) or manifest[k] < 1
    ]
    if not isinstance(manifest.get("identity_sha256"), str):
        problems.append(
            f"identity_sha256 = {manifest.get('identity_sha256')!r}: must be the campaign's SHA-256"
        )
    if problems:
        raise CampaignError(str(path), problems)
    return manifest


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


def chunk_size_for(campaign: Campaign, workers: int, chunk_size: int | None = None) -> int:
    """Runs per chunk: the file's ``chunk_size``, or enough chunks for 8 per worker (so a lost
    or slow chunk is a small share of the work), at most 64 runs (a few seconds each, so a
    scheduler's overhead of milliseconds per task stays far below 10 %), rounded up to whole
    groups of [[run]]s (they share one sea)."""
    size = chunk_size or campaign.chunk_size
    if not size:
        size = min(64, max(1, -(-campaign.runs // (8 * max(workers, 1)))))
    group = len(campaign.labels)
    return max(group, -(-size // group) * group)
