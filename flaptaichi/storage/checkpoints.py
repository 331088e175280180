"""The checkpoint of a running job: `PATH.partial/` with `run.json` (the run's identity) and one `.npz` per
finished chunk, each saved atomically with the SHA-256 of its arrays inside.

On resume a chunk is used only if it opens, its digest matches its arrays, and its arrays have the names, dtypes
and shapes the run expects (`schema`); any other chunk file is removed and its chunk is computed again. The
directory appears whole: it is made as `PATH.partial.new/` with its `run.json`, then renamed into place, so a
kill at any moment leaves either no checkpoint or one that `--resume` accepts.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from flaptaichi.storage.errors import DiskFull, StoreError, is_disk_full
from flaptaichi.storage.files import atomic_write_text, fsync_replace

DIGEST = "sha256"  # the array of a chunk file that holds the digest of the others
Schema = dict[str, tuple[str, tuple[int, ...]]]  # array name -> (dtype as numpy writes it, e.g. "<f8"; shape)
SchemaOf = Callable[[int], Schema]               # chunk index -> the schema of that chunk


def partial_dir(path: Path) -> Path:
    """PATH.partial beside PATH (for a path with no name, such as '/', a name no output has: the output checks
    refuse such a path, and a message that names its checkpoint must not fail first)."""
    return path.parent / (path.name + ".partial")


def _new_dir(path: Path) -> Path:
    return path.with_name(path.name + ".partial.new")


def start_checkpoint(path: Path, meta: dict[str, Any]) -> Path:
    """Create PATH.partial/ with run.json (the run's identity, compared on --resume), all at once."""
    directory, staging = partial_dir(path), _new_dir(path)
    shutil.rmtree(staging, ignore_errors=True)  # left by a run killed here (the caller holds the output lock)
    staging.mkdir(parents=True)
    atomic_write_text(staging / "run.json", json.dumps(meta, indent=1, sort_keys=True))
    staging.rename(directory)
    return directory


def read_checkpoint_meta(path: Path) -> dict[str, Any]:
    """run.json of the checkpoint of `path` (StoreError, one line, if missing, unreadable or not an object)."""
    file = partial_dir(path) / "run.json"
    advice = "use --force to start again"
    try:
        meta = json.loads(file.read_text())
    except FileNotFoundError:
        raise StoreError(f"checkpoint {str(file)!r}: missing, so the interrupted run cannot be resumed; "
                         f"{advice}") from None
    except (OSError, ValueError, RecursionError) as exc:
        raise StoreError(f"checkpoint {str(file)!r}: unreadable ({exc.__class__.__name__}); {advice}") from None
    if not isinstance(meta, dict):
        raise StoreError(f"checkpoint {str(file)!r}: holds a JSON {type(meta).__name__}, expected an object; "
                         f"{advice}")
    return meta


def chunk_file(path: Path, index: int) -> Path:
    return partial_dir(path) / f"chunk-{index:07d}.npz"


def digest(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over every array's name, dtype, shape and bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_chunk(path: Path, index: int, arrays: dict[str, np.ndarray]) -> None:
    """Save one finished chunk atomically, with its digest."""
    file = chunk_file(path, index)
    tmp = file.with_name(file.name + ".tmp.npz")
    try:
        np.savez(tmp, **arrays, **{DIGEST: np.array(digest(arrays))})
        fsync_replace(tmp, file)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if is_disk_full(exc):
            raise DiskFull(f"no space left on the device of {str(file)!r}") from None
        raise


def _matches(arrays: dict[str, np.ndarray], schema: Schema) -> bool:
    if set(arrays) != set(schema):
        return False
    return all(arrays[n].dtype.str == dtype and arrays[n].shape == shape for n, (dtype, shape) in schema.items())


def load_chunk(path: Path, index: int, schema: Schema | None = None) -> dict[str, np.ndarray] | None:
    """A saved chunk, or None if it is missing, unreadable, fails its digest or (given `schema`) its schema."""
    try:
        with np.load(chunk_file(path, index), allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile, KeyError):
        return None
    recorded = arrays.pop(DIGEST, None)
    if recorded is None or recorded.shape != () or str(recorded) != digest(arrays):
        return None
    if schema is not None and not _matches(arrays, schema):
        return None
    return arrays


def done_chunks(path: Path, n_chunks: int, schema_of: SchemaOf | None = None) -> set[int]:
    """Indices of the chunks already saved and intact. A chunk file that does not open, fails its digest or its
    schema is removed, so the resumed run computes that chunk again."""
    done = set()
    for i in range(n_chunks):
        file = chunk_file(path, i)
        if not file.exists():
            continue
        if load_chunk(path, i, schema_of(i) if schema_of else None) is not None:
            done.add(i)
        else:
            file.unlink()
    return done


def checkpoint_bytes(path: Path, n_chunks: int) -> int:
    """The bytes of the saved chunk files (uncompressed arrays): a bound on the data of the assembled file."""
    return sum(chunk_file(path, i).stat().st_size for i in range(n_chunks) if chunk_file(path, i).exists())


def iter_chunks(path: Path, n_chunks: int,
                schema_of: SchemaOf | None = None) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
    """The saved chunks in index order (StoreError if one is missing or fails its check)."""
    for index in range(n_chunks):
        arrays = load_chunk(path, index, schema_of(index) if schema_of else None)
        if arrays is None:
            raise StoreError(f"checkpoint chunk {index} of {str(path)!r} is missing, unreadable or altered; "
                             "run the same command with --resume to compute it again")
        yield index, arrays


def discard_checkpoint(path: Path) -> None:
    """Remove the checkpoint directory once the result file is complete."""
    shutil.rmtree(partial_dir(path), ignore_errors=True)
    shutil.rmtree(_new_dir(path), ignore_errors=True)


def discard(path: Path) -> None:
    """Remove a result and its checkpoint directory (for --force)."""
    discard_checkpoint(path)
    path.with_name(path.name + ".tmp").unlink(missing_ok=True)
    path.unlink(missing_ok=True)
