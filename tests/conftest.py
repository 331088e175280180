"""Shared fixtures: one Taichi initialisation per test session, the shipped configuration."""
from __future__ import annotations

import os

import pytest

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")


@pytest.fixture(scope="session")
def taichi_cpu():
    """Taichi on the CPU, 2 threads, f64 (initialised once)."""
    from flaptaichi.run import engine

    engine.init_taichi("cpu", threads=2)


@pytest.fixture(scope="session")
def config():
    from flaptaichi.model.config import load_config

    return load_config()


@pytest.fixture(scope="session")
def small_config(config):
    """The shipped configuration on a 40-step grid: small runs for file, CLI and cluster tests."""
    return config.with_values(steps=40)
