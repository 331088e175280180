"""One writer per output: an exclusive `fcntl` lock on `PATH.lock`, beside `PATH.partial/`, held for the whole run
(chunks, assembly, rename). A second run on the same PATH refuses at once and touches none of the first one's
files. The lock is released by the kernel when its process dies (kill -9 included), so a stale lock file never
blocks a later run.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from flaptaichi.storage.errors import StoreError
from flaptaichi.storage.files import check_output_path


class OutputBusy(StoreError):
    """Another process holds the lock of this output."""


def lock_file(path: Path) -> Path:
    return path.with_name(path.name + ".lock")


def _holder(file: Path) -> str:
    try:
        pid = file.read_text().strip()
    except OSError:
        return "?"
    return pid if pid.isdigit() else "?"


def _acquire(file: Path) -> int:
    """An open descriptor holding the lock of `file` (retried if the file was replaced while we waited)."""
    while True:
        fd = os.open(file, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise OutputBusy(f"another flaptaichi run (pid {_holder(file)}) is writing "
                             f"{str(file.with_name(file.name[:-len('.lock')]))!r}; wait for it to end") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(file).st_ino
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)  # the holder removed the file between our open and our lock: take the new one


@contextlib.contextmanager
def output_lock(path: str | Path) -> Iterator[None]:
    """Hold the exclusive lock of the output `path` (OutputBusy at once if another process holds it)."""
    path = Path(path)
    check_output_path(path)  # '', '/', a device or a FIFO is no writer's output (and has no lock beside it)
    path.parent.mkdir(parents=True, exist_ok=True)
    file = lock_file(path)
    fd = _acquire(file)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield
    finally:
        file.unlink(missing_ok=True)  # while still holding it, so no waiter locks a removed file
        os.close(fd)
