"""flaptaichi: Monte Carlo reliability of an aircraft flap mechanism (dynamic model in Taichi, results in HDF5)."""
__version__ = "0.1.0"
