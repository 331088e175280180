"""Re-run the numeric, non-timing claims of README.md and docs/**/*.md with their commands; print
claim | measured | match | where found.

Each claim is a snippet of text (found by searching README.md and every docs/**/*.md, so it is located wherever
the text has moved), the command that produces it and the value it states. A claim whose snippet is found
nowhere is reported "not found" (the text changed: update the claim here). Timings ("8 s", "about 2 min") are
not claims. Numbers are compared at the digits they are printed with (half a unit in the last digit, relative).

    nice python bench/readme_claims.py     # the rare-event tables (IS) and FORM/SORM: about 2 min

Not yet covered (each needs a claim entry here): the crude 1e5-sample tables of "Reproducing the paper", the
sensitivity and calibration numbers, the subset column of the rare-event table.

Exit status 1 if any claim does not match or is not found.
"""
from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WEAR_VALUES = (0.0, 0.004, 0.008, 0.012, 0.016, 0.020)
FRICTION_VALUES = (0.14, 0.16, 0.18, 0.20)


@dataclass(frozen=True)
class Claim:
    """`snippet` (a text to find) states `stated` (a number as printed); `measure` gives the measured value."""

    name: str
    snippet: str
    stated: str
    command: str                      # a key of COMMANDS
    measure: Callable[[dict], float]  # from that command's columns


def documents() -> list[Path]:
    """README.md and every docs/**/*.md."""
    return [p for p in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))] if p.is_file()]


def where(snippet: str) -> str:
    """'file:line' of every place the snippet occurs (', '-joined), or '' if none."""
    found = []
    for path in documents():
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if snippet in line:
                found.append(f"{path.relative_to(ROOT)}:{number}")
    return ", ".join(found)


def digits_match(stated: str, measured: float) -> bool:
    """measured rounds to `stated` at its printed precision (e.g. '7.3 %' -> 0.073 +- 0.0005; '5.29e-6')."""
    text = stated.strip()
    percent = text.endswith("%")
    number = text.rstrip("%").strip()
    value = float(number) / (100 if percent else 1)
    mantissa = number.split("e")[0].lstrip("-")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(number.split("e")[1]) if "e" in number else 0
    half = 0.5 * 10.0 ** (exponent - decimals) / (100 if percent else 1)
    return math.isfinite(measured) and abs(measured - value) <= half * (1 + 1e-9)


def run_sweep(args: list[str]) -> dict:
    """The columns of `flaptaichi sweep ... --method M --out tmp.h5` (reliability_file.read_sweep)."""
    from flaptaichi.storage.reliability_file import read_sweep

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "sweep.h5"
        done = subprocess.run([sys.executable, "-m", "flaptaichi", "sweep", *args, "--out", str(out), "--quiet"],
                              capture_output=True, text=True, cwd=ROOT)
        if done.returncode != 0:
            raise RuntimeError(f"flaptaichi sweep {' '.join(args)}: exit {done.returncode}: {done.stderr.strip()}")
        return read_sweep(out)[1]


def run_reliability(args: list[str]) -> dict:
    """Pf of `flaptaichi reliability ... --out tmp.h5`."""
    from flaptaichi.storage.reliability_file import read_result

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rel.h5"
        done = subprocess.run([sys.executable, "-m", "flaptaichi", "reliability", *args, "--out", str(out),
                               "--quiet"], capture_output=True, text=True, cwd=ROOT)
        if done.returncode not in (0, 1):
            raise RuntimeError(f"flaptaichi reliability {' '.join(args)}: exit {done.returncode}: "
                               f"{done.stderr.strip()}")
        result = read_result(out)
        return {"failure_probability": result.failure_probability}


COMMANDS: dict[str, tuple[str, Callable[[], dict]]] = {
    "wear_is": ("flaptaichi sweep wear --values 0:0.020:0.004 --method is",
                lambda: run_sweep(["wear", "--values", "0:0.020:0.004", "--method", "is"])),
    "friction_is": ("flaptaichi sweep friction --values 0.14:0.26:0.02 --wear 0.012 --method is",
                    lambda: run_sweep(["friction", "--values", "0.14:0.26:0.02", "--wear", "0.012", "--method",
                                       "is"])),
    "form_deflection": ("flaptaichi reliability --limit deflection_accuracy --method form",
                        lambda: run_reliability(["--limit", "deflection_accuracy", "--method", "form"])),
    "sorm_deflection": ("flaptaichi reliability --limit deflection_accuracy --method sorm",
                        lambda: run_reliability(["--limit", "deflection_accuracy", "--method", "sorm"])),
}


def _column(key: str, i: int) -> Callable[[dict], float]:
    return lambda columns: float(columns[key][i])


def _table_row_claims(command: str, row_label: str, values: tuple[float, ...], cells: list[str], key: str,
                      label: str) -> list[Claim]:
    """One claim per cell of a README table row ('| row_label | cell | cell |'), the snippet being the row's
    start up to that cell (unique in the documents)."""
    claims = []
    for i, cell in enumerate(cells):
        snippet = f"| {row_label} | " + " | ".join(cells[:i + 1]) + " |"
        claims.append(Claim(f"{label} = {values[i]:g}: {key}", snippet, cell.split(",")[0].split(" [")[0],
                            command, _column(key, i)))
    return claims


def _cov_cells(cells: list[str]) -> list[str]:
    return [c.split(",")[0] for c in cells]


WEAR_PF = ["5.29e-6", "1.941e-4", "7.432e-3", "8.771e-2", "0.3818", "0.7688"]
WEAR_COV = ["7.3 %, 1,355", "6.4 %, 1,355", "5.3 %, 1,355", "4.2 %, 1,355", "3.3 %, 1,355", "4.5 %, 1,408"]
FRICTION_PF = ["4.085e-24", "1.012e-8", "7.616e-2", "0.993"]
FRICTION_COV = ["7.6 %, 2,416", "7.5 %, 1,363", "4.1 %, 1,204", "0.3 %, 1,204"]

CLAIMS: list[Claim] = [
    *_table_row_claims("wear_is", "P_f (IS)", WEAR_VALUES, WEAR_PF, "failure_probability", "Table 2, Delta"),
    *[Claim(f"Table 2, Delta = {v:g}: c.o.v.", "| c.o.v., evaluations | " + " | ".join(WEAR_COV[:i + 1]) + " |",
            _cov_cells(WEAR_COV)[i], "wear_is", _column("coefficient_of_variation", i))
      for i, v in enumerate(WEAR_VALUES)],
    *_table_row_claims("friction_is", "P_f (IS)", FRICTION_VALUES, FRICTION_PF, "failure_probability",
                       "Table 3, mu"),
    *[Claim(f"Table 3, mu = {v:g}: c.o.v.", "| c.o.v., evaluations | " + " | ".join(FRICTION_COV[:i + 1]) + " |",
            _cov_cells(FRICTION_COV)[i], "friction_is", _column("coefficient_of_variation", i))
      for i, v in enumerate(FRICTION_VALUES)],
    Claim("FORM, deflection, wear 0", "| 5.90e-6, 13 % (59 failures) | 5.684e-6 |", "5.684e-6", "form_deflection",
          lambda c: c["failure_probability"]),
    Claim("SORM, deflection, wear 0", "| 5.90e-6, 13 % (59 failures) | 5.684e-6 | 5.730e-6 |", "5.730e-6",
          "sorm_deflection", lambda c: c["failure_probability"]),
]


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args(argv)
    outputs: dict[str, dict] = {}
    bad = 0
    print("| claim | stated | measured | match | where found | command |")
    print("|---|---|---|---|---|---|")
    for claim in CLAIMS:
        found = where(claim.snippet)
        command, run = COMMANDS[claim.command]
        if claim.command not in outputs:
            outputs[claim.command] = run()
        measured = claim.measure(outputs[claim.command])
        ok = digits_match(claim.stated, measured)
        shown = f"{100 * measured:.2f} %" if claim.stated.endswith("%") else f"{measured:.4g}"
        match = ("yes" if ok else "NO") if found else "not found"
        bad += match != "yes"
        print(f"| {claim.name} | {claim.stated} | {shown} | {match} | {found or '—'} | `{command}` |")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
