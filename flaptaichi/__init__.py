"""flaptaichi: Monte Carlo reliability of an aircraft flap mechanism (dynamic model in Taichi, results in HDF5)."""
from importlib.metadata import version

__version__ = version("flaptaichi")
