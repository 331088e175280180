"""flaptaichi: Monte Carlo reliability of an aircraft flap mechanism (dynamic model in Taichi, results in HDF5).

The Python API (flaptaichi.api) is re-exported here: ``import flaptaichi as ft; ft.mc(samples=1e4)``. It is
imported on first use, so ``import flaptaichi`` stays cheap (no Taichi until a model runs).
"""
from importlib.metadata import PackageNotFoundError, version
from typing import Any

try:
    __version__ = version("flaptaichi")  # from git when built (setuptools-scm): tag, commits since, commit
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

API = ("load_config", "mc", "reliability", "sensitivity", "life", "calibrate", "open_result")
PACKAGES = ("reliability", "sensitivity")  # sub-packages of the same names, callable as the API (api_alias)
__all__ = ["__version__", *API]


def __getattr__(name: str) -> Any:
    """flaptaichi.mc etc.: the functions of flaptaichi.api, imported on first use."""
    import importlib

    if name in PACKAGES:
        return importlib.import_module(f"flaptaichi.{name}")
    if name in API:
        return getattr(importlib.import_module("flaptaichi.api"), name)
    raise AttributeError(f"module 'flaptaichi' has no attribute {name!r}")
