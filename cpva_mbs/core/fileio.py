"""Atomic file writes: a temporary file in the target folder, then a rename. A crash or an
interrupt leaves the previous file or none, never a half-written one."""
from __future__ import annotations

import json
import math
import os
import re
import socket
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, Iterator

import numpy as np


STALE_TMP_AGE_S = 3600.0
"""A temporary file that carries no live writer of this host is stale after this long, s
(the fallback for files written on another host of a shared file system, or untagged)."""


_TMP_NAME = re.compile(r"^\.(?P<target>.+)\.(?P<pid>\d+)@(?P<host>[A-Za-z0-9_-]+)\.[^.]+\.tmp$")


def _writer_tag() -> str:
    """``<pid>@<host>`` of this process, carried in the names of its temporary files."""
    host = "".join(c if c.isalnum() or c in "-_" else "-" for c in socket.gethostname())[:40] or "host"
    return f"{os.getpid()}@{host}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    try:  # a zombie (killed, not yet reaped) is no writer
        with open(f"/proc/{pid}/stat", encoding="ascii") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _remove_if_stale(tmp: Path, max_age_s: float) -> bool:
    here = _writer_tag().split("@", 1)[1]
    tag = _TMP_NAME.match(tmp.name)
    try:
        if tag and tag["host"] == here:
            stale = not _pid_alive(int(tag["pid"]))
        else:
            stale = time.time() - tmp.stat().st_mtime > max_age_s
        if stale:
            tmp.unlink()
        return stale
    except OSError:  # gone meanwhile, or not ours to delete
        return False


def remove_stale_tmp(path: str | Path, *, max_age_s: float = STALE_TMP_AGE_S) -> list[Path]:
    """Delete the temporary files that :func:`atomic_open` left beside ``path`` (a process
    killed while writing, e.g. by SIGKILL), never one a live process is still writing.

    A temporary file names its writer (``.<name>.<pid>@<host>.<random>.tmp``): it is stale when
    that process no longer runs on this host, or, for a file of another host or without the
    tag, when it was last modified more than ``max_age_s`` ago (s). Returns the files removed."""
    path = Path(path)
    try:
        candidates = list(path.parent.glob(f".{path.name}.*.tmp"))
    except OSError:
        return []
    return [tmp for tmp in candidates if _remove_if_stale(tmp, max_age_s)]


def sweep_stale_tmp(folder: str | Path, *, max_age_s: float = STALE_TMP_AGE_S) -> list[Path]:
    """:func:`remove_stale_tmp` for every temporary file in ``folder`` (``.*.tmp``)."""
    try:
        candidates = list(Path(folder).glob(".*.tmp"))
    except OSError:
        return []
    return [tmp for tmp in candidates if _remove_if_stale(tmp, max_age_s)]


def current_umask() -> int:
    """The process's file-mode creation mask (read from ``/proc/self/status`` where the
    kernel gives it, else by setting and restoring it)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing; on success it replaces ``path``.

    The file gets the permissions a plain ``open`` would give it (``0o666`` less the umask),
    not the temporary file's private ``0o600``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{_writer_tag()}.", suffix=".tmp", dir=path.parent)
    try:
        try:
            os.fchmod(fd, 0o666 & ~current_umask())
        except OSError:  # a file system without modes: keep mkstemp's
            pass
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def json_default(value):
    """NumPy scalars and arrays to plain JSON."""
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return repr(value)


def write_json(path: str | Path, data: dict) -> Path:
    """Write ``data`` as indented strict JSON, atomically: a NaN or infinity is written as
    ``null`` and its dotted path listed under ``"undefined"`` with the reason
    (:func:`json_safe`), since strict parsers reject NaN."""
    reasons: dict[str, str] = {}
    data = json_safe(data, reasons)
    if reasons and isinstance(data, dict):
        data["undefined"] = {**(data.get("undefined") or {}), **reasons}
    with atomic_open(path) as fh:
        json.dump(data, fh, indent=2, default=json_default, allow_nan=False)
    return Path(path)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8), atomically."""
    with atomic_open(path) as fh:
        fh.write(text)
    return Path(path)


def atomic_savez(path: str | Path, *, compress: bool = False, **arrays) -> Path:
    """``np.savez`` (or ``np.savez_compressed``) to ``path``, atomically.

    Uncompressed by default: simulation histories are float noise to zlib (measured on a
    160 000-sample roller-slot result: 70 MB compressed against 95 MB stored, but 3.7 s to
    write against 0.12 s, and 5x slower to read)."""
    with atomic_open(path, "wb") as fh:
        (np.savez_compressed if compress else np.savez)(fh, **arrays)
    return Path(path)


def json_safe(data: Any, reasons: dict[str, str] | None = None, _path: str = "") -> Any:
    """``data`` with every non-finite float (NaN, inf) replaced by ``None``; for each, the
    dotted path -> a reason goes into ``reasons`` (strict JSON parsers reject NaN). NumPy
    scalars and arrays become plain values."""
    if isinstance(data, np.ndarray):
        data = data.tolist()
    elif isinstance(data, (np.floating, np.integer, np.bool_)):
        data = data.item()
    if isinstance(data, float) and not math.isfinite(data):
        if reasons is not None:
            reasons[_path or "."] = f"undefined ({data!r} computed)"
        return None
    if isinstance(data, dict):
        return {k: json_safe(v, reasons, f"{_path}.{k}" if _path else str(k)) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [json_safe(v, reasons, f"{_path}[{i}]") for i, v in enumerate(data)]
    return data
