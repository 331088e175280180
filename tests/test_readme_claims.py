"""bench/readme_claims.py stays runnable: its number comparison and its search of README.md and docs/**/*.md."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _load():
    spec = importlib.util.spec_from_file_location("bench_readme_claims", ROOT / "bench" / "readme_claims.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


CLAIMS = _load()


def test_numbers_match_at_their_printed_digits():
    assert CLAIMS.digits_match("7.3 %", 0.07349) and not CLAIMS.digits_match("7.3 %", 0.0736)
    assert CLAIMS.digits_match("5.29e-6", 5.2949e-6) and not CLAIMS.digits_match("5.29e-6", 5.296e-6)
    assert not CLAIMS.digits_match("0.7688", 0.764)  # the stale Table 2 row the issue found
    assert not CLAIMS.digits_match("0.3818", float("nan"))


def test_every_claim_has_its_command_and_the_search_covers_docs(tmp_path, monkeypatch):
    assert all(claim.command in CLAIMS.COMMANDS for claim in CLAIMS.CLAIMS)
    (tmp_path / "docs" / "reference").mkdir(parents=True)
    (tmp_path / "README.md").write_text("short\n")
    (tmp_path / "docs" / "reference" / "rare.md").write_text("x\n| P_f (IS) | 5.29e-6 |\n")
    monkeypatch.setattr(CLAIMS, "ROOT", tmp_path)
    assert CLAIMS.where("| P_f (IS) | 5.29e-6 |") == "docs/reference/rare.md:2"
    assert CLAIMS.where("| P_f (IS) | 1 |") == ""
