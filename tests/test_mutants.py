"""The reduced CI form of bench/mutants.py: every mutation's old text is present exactly once in its file, so a
refactor that moves the code makes this fail instead of letting the mutation check rot silently."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _load():
    spec = importlib.util.spec_from_file_location("bench_mutants", ROOT / "bench" / "mutants.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


MUTANTS = _load()


@pytest.mark.parametrize("mutant", MUTANTS.MUTANTS, ids=lambda m: m.name)
def test_mutation_pattern_is_present_exactly_once(mutant):
    assert mutant.old != mutant.new
    assert MUTANTS.occurrences(mutant, ROOT) == 1, (mutant.name, mutant.file, mutant.old)
    assert mutant.tests and all((ROOT / t).is_file() for t in mutant.tests if t.startswith("tests/"))


def test_mutants_are_many_and_distinct():
    names = [m.name for m in MUTANTS.MUTANTS]
    assert len(names) >= 20 and len(set(names)) == len(names)
