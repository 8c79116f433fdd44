"""Writing output files: atomically, and never outside the folder asked for.

Every command that writes (simulate, reproduce, campaign and its reports, tune, robustness, the
rerun figures) writes through :func:`write_atomic`: the name must stay inside the output folder,
also through symbolic links (a link planted as ``summary.csv`` that points elsewhere is refused,
not followed), and the file is written under a temporary name in its folder, flushed and renamed,
so a full disk or a kill leaves the earlier version (or nothing), never a truncated file.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Callable
from pathlib import Path, PurePosixPath
from typing import IO, Any

from ..errors import OutputError

__all__ = ["OutputError", "TEMPORARY_SUFFIX", "inside", "write_atomic", "write_csv", "save_figure"]

TEMPORARY_SUFFIX = ".offshore-crane-tmp"
"""The suffix of a file being written (``.NAME.<random letters>.offshore-crane-tmp`` beside it)."""


def inside(root: str | Path, name: str) -> bool:
    """Whether ``root/name`` stays inside ``root``, also through symbolic links (those of the
    name's folders and a link at the name itself are followed to where they lead)."""
    parts = PurePosixPath(name).parts
    if not parts or PurePosixPath(name).is_absolute() or ".." in parts or "\\" in name:
        return False
    real = Path(root).resolve()
    target = (Path(root) / name).resolve()
    return target == real or real in target.parents


def _create_temporary(folder: Path, name: str) -> tuple[int, str]:
    """A new file ``folder/.NAME.<random>.offshore-crane-tmp``, opened for writing with mode
    0o666 less the umask, as ``open`` makes one (``tempfile.mkstemp`` makes 0o600, and reading
    the umask to widen that means setting it, which is not thread-safe)."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        tmp = folder / f".{name}.{secrets.token_hex(6)}{TEMPORARY_SUFFIX}"
        try:
            return os.open(tmp, flags, 0o666), str(tmp)
        except FileExistsError:
            continue
    raise FileExistsError(f"no unused temporary name for {name} in {folder}")


def write_atomic(root: str | Path, name: str, write: Callable[[IO[bytes]], Any], context: str = "") -> Path:
    """Writes ``root/name`` atomically: ``write`` fills a binary file, which then replaces the
    old one in one rename. Its folder is created if missing.

    Raises
    ------
    OutputError
        If the name leaves ``root`` (``..``, an absolute path or a symbolic link pointing out),
        is a folder, or cannot be written (the message names the file and the reason, then
        ``context``); the earlier version of the file, if any, is left as it was.
    """
    root = Path(root)
    path = root / name
    if not inside(root, name):
        raise OutputError(f"{path}: would be written outside the output folder {root}; refused")
    if path.is_dir():
        raise OutputError(f"{path}: exists and is not a file, so it cannot be replaced")
    tail = f"; {context}" if context else ""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = _create_temporary(path.parent, path.name)
    except OSError as e:
        raise OutputError(f"{path}: cannot be written: {e.strerror or e}{tail}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(e, OSError):
            raise OutputError(
                f"{path}: cannot be written: {e.strerror or e}{tail} (an earlier version of it, if any, is unchanged)"
            ) from None
        raise
    return path


def write_csv(root: str | Path, name: str, frame: Any) -> Path:
    """A pandas DataFrame as ``root/name`` (CSV without the index), atomically."""
    return write_atomic(root, name, lambda f: frame.to_csv(f, index=False, encoding="utf-8"))


def save_figure(root: str | Path, name: str, figure: Any, dpi: int = 110) -> Path:
    """A matplotlib figure as the PNG ``root/name``, atomically."""
    return write_atomic(root, name, lambda f: figure.savefig(f, format="png", dpi=dpi))
