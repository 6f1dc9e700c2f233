"""Atomic output directories: a run's files appear only when the whole run succeeded.

:func:`staged_directory` checks the output path before any work (not a file, not under a
file, writable), hands out a fresh temporary directory next to it, and on success moves the
files into place; on any failure it deletes the temporary directory (and any parent it
created), so a failed run never leaves a ``metrics.json`` that looks like a success. A
previous successful run in the same directory stays untouched until the new one succeeds.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from setbased.errors import InvalidParameterError

__all__ = ["check_output_dir", "staged_directory"]

log = logging.getLogger(__name__)


def check_output_dir(out_dir: Path, *, field: str = "out_dir") -> Path:
    """Check that ``out_dir`` can be created or written, without creating anything.

    Returns:
        The nearest existing ancestor of ``out_dir`` (``out_dir`` itself if it exists).

    Raises:
        InvalidParameterError: ``out_dir`` is a file, lies under a file, or the nearest
            existing directory is not writable.
    """
    path = Path(out_dir)
    if "\x00" in str(path):  # pathlib answers "does not exist" for such a path
        raise InvalidParameterError(field, str(path), "contains a NUL byte")
    try:
        is_file = path.exists() and not path.is_dir()
        ancestor = path
        while not ancestor.exists():
            ancestor = ancestor.parent
    except (OSError, ValueError) as exc:  # a name too long, a NUL byte
        raise InvalidParameterError(
            field, str(path), f"is not a usable path ({_reason(exc)})"
        ) from None
    if is_file:
        raise InvalidParameterError(field, str(path), "is an existing file, not a directory")
    if not ancestor.is_dir():
        raise InvalidParameterError(
            field, str(path), f"lies under the file {str(ancestor)!r}, not a directory"
        )
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise InvalidParameterError(field, str(path), f"{str(ancestor)!r} is not writable")
    return ancestor


@contextmanager
def staged_directory(out_dir: Path, *, field: str = "out_dir") -> Iterator[Path]:
    """Yield a temporary directory next to ``out_dir``; move its files there on success.

    If ``out_dir`` does not exist (or is empty) the temporary directory is renamed to it in
    one step; otherwise each file replaces its namesake in ``out_dir`` (other files stay).

    Raises:
        InvalidParameterError: ``out_dir`` cannot be written (checked before the body runs).
    """
    out_dir = Path(out_dir)
    check_output_dir(out_dir, field=field)
    created = _missing_parents(out_dir.parent)
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name[:40]}.partial-", dir=out_dir.parent))
    except (OSError, ValueError) as exc:
        _remove_empty(created)
        raise InvalidParameterError(
            field, str(out_dir), f"cannot be written ({_reason(exc)})"
        ) from None
    try:
        yield stage
        _commit(stage, out_dir)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        _remove_empty(created)
        raise


def _commit(stage: Path, out_dir: Path) -> None:
    if out_dir.is_dir() and not out_dir.is_symlink() and not any(out_dir.iterdir()):
        out_dir.rmdir()
    if not out_dir.exists():
        stage.chmod(0o777 & ~_umask())  # mkdtemp made it 0o700
        os.replace(stage, out_dir)
        return
    for item in sorted(stage.rglob("*"), key=lambda p: len(p.parts)):
        target = out_dir / item.relative_to(stage)
        if item.is_dir():
            target.mkdir(exist_ok=True)
        else:
            os.replace(item, target)
    shutil.rmtree(stage, ignore_errors=True)
    log.debug("merged the run's files into the existing directory %s", out_dir)


def _missing_parents(path: Path) -> list[Path]:
    missing: list[Path] = []
    while not path.exists():
        missing.append(path)
        path = path.parent
    return missing


def _remove_empty(dirs: list[Path]) -> None:
    for path in dirs:  # deepest first
        try:
            path.rmdir()
        except OSError:
            return


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _reason(exc: Exception) -> str:
    return exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
