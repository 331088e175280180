"""Small text inputs (target CSVs, TOML overlays) read with a bound: a regular file (a FIFO or a device such as
/dev/zero would block the reader or never end), at most a stated size, UTF-8. Errors name the file in one line."""
from __future__ import annotations

from pathlib import Path

from flaptaichi.display import shown_path
from flaptaichi.storage.files import MIB, not_a_regular_file

MAX_TEXT_BYTES = 4 * MIB   # a target table or a configuration layer is a few kB; more is not one of ours


class TextFileError(ValueError):
    """A text input is not a regular file, too big or not UTF-8."""


def read_small_text(path: Path, what: str, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of the regular file `path` of at most `max_bytes` (TextFileError, one line, otherwise)."""
    path = Path(path)
    where = f"{what} {shown_path(path)}"
    if problem := not_a_regular_file(path):
        raise TextFileError(f"{where}: {problem}")
    size = path.stat().st_size
    if size > max_bytes:
        raise TextFileError(f"{where}: {size / MIB:.1f} MiB, more than the {max_bytes / MIB:.0f} MiB a {what} "
                            "can be")
    try:
        with open(path, "rb") as handle:
            data = handle.read(max_bytes + 1)
        if len(data) > max_bytes:
            raise TextFileError(f"{where}: more than {max_bytes / MIB:.0f} MiB (it grew while read)")
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise TextFileError(f"{where}: is not UTF-8 text") from None
    except OSError as exc:
        raise TextFileError(f"{where}: cannot be read ({exc.strerror or exc.__class__.__name__})") from None
