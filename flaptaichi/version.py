"""The installed version of flaptaichi: derived from git when it was built (setuptools-scm: tag, commits since,
commit), "0+unknown" for a source tree that was never installed."""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("flaptaichi")
except PackageNotFoundError:
    __version__ = "0+unknown"
