"""The output folder: checked before anything runs, written file by file, with a manifest.

Each file is written under a temporary name in its folder and then renamed over the old one
(``os.replace``, :func:`~offshore_crane.io.files.write_atomic`), so that a full disk or an
interruption leaves either the old file or the new one, never a file cut short. Nothing is
written outside the folder. The folder keeps a manifest, ``offshore-crane-outputs.json``, of the
files the runs wrote there and which experiment wrote each (``owners``): a later run replaces its
files and removes the earlier ones of the same experiments that it does not write itself (a run or
figure that no longer exists would otherwise stay mixed in with the new ones) and says which; the
files of other experiments are kept, unless ``clean`` (``reproduce``, ``simulate --clean``). A
folder that holds other files (no manifest, or files of ours that the manifest does not list) is
refused unless ``overwrite`` (``--overwrite``): then the files of the names this run writes are
replaced and every other file is left alone.
"""

from __future__ import annotations

import contextlib
import json
import re
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from .files import TEMPORARY_SUFFIX, OutputError, inside, write_atomic

__all__ = ["MANIFEST", "OutputFolder"]

MANIFEST = "offshore-crane-outputs.json"
"""The file in an output folder that lists what the last run wrote there."""


def _listing(names: Sequence[str], limit: int = 6) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


class OutputFolder:
    """An output folder checked before anything runs, and the writer of its files.

    ``OutputFolder(root, names, overwrite, pattern, owners, clean)`` creates the folder and its
    subfolders, checks that every file of ``names`` (relative paths, from the writers'
    ``output_names``) can be written there and stays inside it, and applies the manifest rule of
    the module docs. Afterwards ``replaced`` lists the existing files that will be replaced,
    ``stale`` the files of the earlier runs that this one does not write and removes (by
    :meth:`finish`), and ``kept`` those it leaves. ``pattern`` matches the names a manifest may
    list as ours (the writers' ``OURS``; None: any name inside). ``owners`` names what wrote each
    planned file (a scenario's name); without ``clean`` only the earlier files of this run's
    owners are stale, so a second scenario written into the folder keeps the first one's.

    Raises
    ------
    OutputError
        A folder that is a file, cannot be created or written, or holds files of other
        origin (without ``overwrite``); a name that would leave the folder.
    """

    def __init__(
        self,
        root: str | Path,
        names: Sequence[str],
        overwrite: bool = False,
        pattern: re.Pattern[str] | None = None,
        owners: Mapping[str, str] | None = None,
        clean: bool = True,
    ):
        self.root = Path(root)
        self.pattern = pattern
        self.owners = dict(owners or {})
        self.names = list(names)
        self.written: list[Path] = []
        self.removed: list[str] = []
        root = self.root
        if root.exists() and not root.is_dir():
            raise OutputError(
                f"{root}: the output folder is a file; give a folder (new, empty, or one written before)"
            )
        try:
            root.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputError(f"{root}: the output folder cannot be created: {e.strerror or e}") from None
        for name in self.names:
            if not inside(root, name):
                raise OutputError(f"{name}: would be written outside the output folder {root}; refused")
            target = root / name
            if target.exists() and not target.is_file():
                raise OutputError(f"{target}: exists and is not a file, so it cannot be replaced")
        previous, previous_owners, problem = self._read_manifest()
        planned = set(self.names)
        existing = [n for n in self.names if (root / n).exists()]
        ours = set(previous or ())
        foreign = [n for n in existing if n not in ours]
        if not overwrite:
            if problem:
                raise OutputError(
                    f"{root / MANIFEST}: {problem}; pass --overwrite (overwrite=True) to write into {root} anyway"
                )
            if previous is None and self._has_entries():
                raise OutputError(
                    f"{root}: the folder is not empty and holds no {MANIFEST} of an earlier offshore-crane run; choose a "
                    "new or empty folder, or pass --overwrite (overwrite=True) to write into it (files of the names this "
                    "run writes are then replaced, nothing else is touched)"
                )
            if foreign:
                raise OutputError(
                    f"{root}: {_listing(foreign)} exist(s) but {MANIFEST} does not list them as written by an earlier run; "
                    "move them away or pass --overwrite (overwrite=True) to replace them"
                )
        self.previous = sorted(ours)
        self.replaced = existing
        writing = set(self.owners.values())
        earlier = sorted(n for n in ours - planned if (root / n).is_file())
        # A file the manifest names no owner of (written by an earlier version) is this run's, as
        # every file was then: stale if this run does not write it.
        self.stale = [
            n for n in earlier if clean or n not in previous_owners or previous_owners[n] in writing
        ]
        self.kept = [n for n in earlier if n not in self.stale]
        self.kept_owners = {n: previous_owners[n] for n in self.kept if n in previous_owners}
        for folder in sorted({(root / n).parent for n in self.names} | {root}):
            try:
                folder.mkdir(parents=True, exist_ok=True)
                with tempfile.TemporaryFile(dir=folder):
                    pass
            except OSError as e:
                raise OutputError(f"{folder}: cannot write there: {e.strerror or e}") from None
        self._manifest(sorted(ours | planned), {**previous_owners, **self.owners}, complete=False)

    def _read_manifest(self) -> tuple[list[str] | None, dict[str, str], str]:
        """The files the manifest lists (only names of ours inside the folder), or None if there
        is none; what wrote each, where it says; and a problem with it ("" if none)."""
        path = self.root / MANIFEST
        if not path.exists():
            return None, {}, ""
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            files = data["files"]
            if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
                raise ValueError("'files' is not a list of names")
            owners = data.get("owners", {})
            if not isinstance(owners, dict):
                raise ValueError("'owners' is not a table of names")
        except (OSError, ValueError, KeyError, TypeError) as e:
            return None, {}, f"cannot be read as a manifest ({e})"
        listed = [
            f for f in files if (self.pattern is None or self.pattern.fullmatch(f)) and inside(self.root, f)
        ]
        return listed, {f: o for f, o in owners.items() if f in listed and isinstance(o, str)}, ""

    def _has_entries(self) -> bool:
        for entry in self.root.iterdir():
            if entry.name == MANIFEST:
                continue
            if (
                entry.name == "runs"
                and entry.is_dir()
                and not entry.is_symlink()
                and not any(entry.iterdir())
            ):
                continue
            return True
        return False

    def _manifest(self, files: Sequence[str], owners: Mapping[str, str], complete: bool) -> None:
        from .._core import __version__

        listed = list(files)
        text = json.dumps(
            {
                "written_by": f"offshore-crane {__version__}",
                "complete": complete,
                "files": listed,
                "owners": {f: owners[f] for f in listed if f in owners},
            },
            indent=1,
        )
        self._atomic(MANIFEST, lambda f: f.write(text.encode("utf-8")))

    def _atomic(self, name: str, write: Callable[[IO[bytes]], Any]) -> Path:
        return write_atomic(
            self.root, name, write, f"{len(self.written)} of {len(self.names)} files were written"
        )

    def write(self, name: str, write: Callable[[IO[bytes]], Any]) -> Path:
        """Writes one planned file atomically: ``write`` gets a binary file to fill."""
        if name not in self.names:
            raise OutputError(f"{name}: not among the planned outputs of this run")  # a bug, not an input
        path = self._atomic(name, write)
        self.written.append(path)
        return path

    def finish(self) -> list[str]:
        """Removes the stale files of the earlier run and our leftover temporary files, and
        writes the manifest of this run. Returns the names removed."""
        removed = []
        for name in self.stale:
            try:
                (self.root / name).unlink()
                removed.append(name)
            except FileNotFoundError:
                pass
            except OSError as e:
                raise OutputError(
                    f"{self.root / name}: a stale file of the earlier run cannot be removed: {e.strerror or e}"
                ) from None
        for folder in {(self.root / n).parent for n in self.names} | {self.root}:
            for leftover in folder.glob(f".*{TEMPORARY_SUFFIX}"):
                with contextlib.suppress(OSError):
                    leftover.unlink()
        self._manifest(sorted({*self.names, *self.kept}), {**self.kept_owners, **self.owners}, complete=True)
        self.removed = removed
        return removed
