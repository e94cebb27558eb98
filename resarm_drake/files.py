"""Files the package writes: atomically, as strict JSON, and checked before the work starts.

* ``atomic_write_bytes`` / ``atomic_write_text``: write a temporary
  file beside the target, fsync it, rename it over the target and fsync the
  folder, so that a reader (or a run killed at any moment) sees the old file
  or the new one, never half of one.
* ``save_figure``: a matplotlib figure, the same way.
* ``append_jsonl``: one record appended to a JSON-lines log (a study's
  runs as they finish), always on a line of its own.
* ``strict_json``: ``json.dumps`` that never writes ``NaN`` / ``Infinity``
  (not JSON): non-finite numbers become ``null``; numpy scalars and arrays
  become numbers and lists.
* ``check_writable_file`` / ``check_writable_folder``: raise a
  ``ParameterError`` before a long run when its
  output could not be written afterwards.
"""

from __future__ import annotations

import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import ParameterError

#: Version of the JSON results (``resarm optimal|collocate|plan --json``, result.json): the
#: ``segments`` form [{"torque": [...], "duration": s}, ...] and the keys beside it.
SCHEMA_VERSION = 1


def versions() -> dict:
    """The package, Drake, numba and numpy versions, recorded in every result."""
    from importlib import metadata
    out = {}
    for name in ("resarm_drake", "drake", "numba", "numpy"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - a platform without folder descriptors
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Permissions of a written file: those of open(path, "w") under this process's umask.
_FILE_MODE = 0o666 & ~_umask()


def atomic_write_bytes(path, data: bytes) -> None:
    """Replace ``path`` by ``data`` in one step (temporary file, fsync, rename)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _FILE_MODE)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    _fsync_folder(path.parent)


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def append_jsonl(path, record) -> None:
    """Append ``record`` as one JSON line.  After a partial last line (a study killed while
    it wrote) the record starts a new line, so that the partial line costs only itself."""
    with open(path, "a+b") as f:
        if f.tell() > 0:
            f.seek(-1, os.SEEK_END)
            if f.read(1) != b"\n":
                f.write(b"\n")
        f.write((json.dumps(record) + "\n").encode())


def save_figure(fig, path, **kwargs) -> None:
    """``fig.savefig`` through ``atomic_write_bytes`` (the format from the file name)."""
    path = Path(path)
    buf = io.BytesIO()
    fmt = path.suffix.lstrip(".").lower() or "png"
    fig.savefig(buf, format=fmt, **kwargs)
    atomic_write_bytes(path, buf.getvalue())


def jsonable(obj):
    """``obj`` with numpy types as Python ones and non-finite floats as None."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def strict_json(obj, **kwargs) -> str:
    """JSON text of ``obj`` with no NaN / Infinity (those become null)."""
    return json.dumps(jsonable(obj), allow_nan=False, **kwargs)


def check_writable_folder(folder, what: str) -> Path:
    """Create ``folder`` if needed and check that a file can be written in it."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ParameterError(f"{what} {folder}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".write-check.", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ParameterError(f"{what} {folder}: cannot write there ({exc.strerror or exc})") \
            from None
    return folder


def check_writable_file(path, what: str, suffix: str | None = None) -> Path:
    """Check that ``path`` can be written (its folder exists and is writable; not a folder)."""
    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix:
        raise ParameterError(f"{what} needs a {suffix} file name, got {str(path)!r}")
    if path.is_dir():
        raise ParameterError(f"{what} {path}: is a folder")
    parent = path.parent
    if not parent.is_dir():
        raise ParameterError(f"{what} {path}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ParameterError(f"{what} {path}: cannot write there")
    return path


#: The lock file of a run folder, held (``fcntl.flock``) for the run's life.
LOCK_FILE = ".resarm.lock"


class RunFolderLock:
    """An exclusive lock on a run folder for the run's life: a second run (``--overwrite``,
    ``--resume`` or ``--out`` of the same folder) is refused while the first holds it.  The
    lock goes with the process (a killed run leaves no stale lock)."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self._file = None

    def acquire(self) -> RunFolderLock:
        import fcntl
        path = self.folder / LOCK_FILE
        try:
            f = open(path, "a+")
        except OSError as exc:
            raise ParameterError(f"{self.folder}: cannot create its lock file "
                                 f"({exc.strerror or exc})") from None
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.seek(0)
            holder = f.read().strip()
            f.close()
            raise ParameterError(f"{self.folder} is in use by another run"
                                 f"{f' (process {holder})' if holder else ''}: wait for it to "
                                 "end, or choose another folder") from None
        f.seek(0)
        f.truncate()
        f.write(str(os.getpid()))
        f.flush()
        self._file = f
        return self

    def release(self):
        if self._file is not None:
            import fcntl
            try:
                fcntl.flock(self._file.fileno(), fcntl.LOCK_UN)
            finally:
                self._file.close()
                self._file = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False


def foreign_entries(folder, own=()) -> list:
    """The names in ``folder`` that a run did not write (hidden names aside)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir()
                  if not p.name.startswith(".") and p.name not in own)
