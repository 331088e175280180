"""The nominal-trajectory file (`flaptaichi mc --nominal`): one simulated stroke of the nominal mechanism."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import h5py
import numpy as np

from flaptaichi.model.layout import STATE_UNITS, UNKNOWN_UNITS
from flaptaichi.storage.files import atomic_file, require_space
from flaptaichi.storage.h5_datasets import attach_dimensions, dataset
from flaptaichi.storage.schema import STAT_UNITS
from flaptaichi.storage.store import FORMAT_VERSION

FORMAT = "flaptaichi-nominal"


def write_nominal(path: Path, time: np.ndarray, channels: dict[str, np.ndarray], state: dict[str, np.ndarray],
                  unknowns: dict[str, np.ndarray], attrs: dict[str, Any]) -> None:
    """One nominal trajectory: /time, /nominal/<channel>, /nominal/state/<q>, /nominal/unknowns/<x>."""
    require_space(Path(path), sum(np.asarray(v).nbytes for d in (channels, state, unknowns) for v in d.values()))
    with atomic_file(path) as tmp, h5py.File(tmp, "w") as f:
        dataset(f, "time", time, "s")
        g = f.create_group("nominal")
        for name, values in channels.items():
            dataset(g, name, values, STAT_UNITS.get(name))
        for group_name, arrays, units in (("state", state, STATE_UNITS), ("unknowns", unknowns, UNKNOWN_UNITS)):
            sub = g.create_group(group_name)
            for name, values in arrays.items():
                dataset(sub, name, values, units.get(name))
        attach_dimensions(f)
        for key, value in {"format": FORMAT, "format_version": FORMAT_VERSION, **attrs}.items():
            f.attrs[key] = value
