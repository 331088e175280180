"""flaptaichi: Monte Carlo reliability of an aircraft flap mechanism (dynamic model in Taichi, results in HDF5)."""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("flaptaichi")  # from git when built (setuptools-scm): tag, commits since, commit
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"
