"""The Python API (flaptaichi.api): the same numbers, files and errors as the command line for the same arguments."""
from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest

import flaptaichi as ft
from cli_helpers import ENV, cli
from flaptaichi.calibration.targets import TargetError
from flaptaichi.model.config import ConfigError
from flaptaichi.model.constraints import OptionError
from flaptaichi.storage.errors import StoreError

SMALL = {"samples": "300", "steps": "40", "chunk": "100", "threads": "2", "seed": "7"}
RUN_ATTRS = ("command", "created", "wall_time_s", "samples_per_second", "git_commit", "computed_samples")


def _args(options: dict[str, str]) -> list[str]:
    return [a for key, value in options.items() for a in (f"--{key.replace('_', '-')}", value)]


def _datasets(path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out


def _attrs(path) -> dict[str, object]:
    with h5py.File(path, "r") as f:
        return {k: v for k, v in f.attrs.items() if k not in RUN_ATTRS}


def _same_file(a, b) -> None:
    da, db = _datasets(a), _datasets(b)
    assert da.keys() == db.keys()
    for name in da:
        np.testing.assert_array_equal(da[name], db[name], err_msg=name)
    aa, ab = _attrs(a), _attrs(b)
    assert aa.keys() == ab.keys()
    for key in aa:
        assert np.array_equal(aa[key], ab[key]), key


def _without_timing(text: str) -> list[str]:
    return [line for line in text.splitlines() if "wall time" not in line and not line.startswith("wrote")]


def test_import_is_cheap_and_lazy():
    """`import flaptaichi` and looking up ft.mc import neither Taichi nor typer."""
    code = ("import sys, flaptaichi as ft; ft.mc; ft.open_result; "
            "print(sorted(m for m in ('taichi', 'typer', 'h5py', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, check=True)
    assert out.stdout.strip() == "[]"
    with pytest.raises(AttributeError):
        ft.not_an_api_function  # noqa: B018


def test_mc_writes_the_file_the_command_writes(tmp_path, taichi_cpu):
    cli_out = tmp_path / "cli.h5"
    done = cli("mc", *_args(SMALL), "--set", "friction.mu=0.2", "--out", str(cli_out), "--quiet")
    assert done.returncode == 0, done.stderr
    run = ft.mc(**SMALL, set={"friction.mu": 0.2}, out=tmp_path / "api.h5", quiet=True)
    _same_file(cli_out, run.path)
    assert _without_timing(run.summary()) == _without_timing(done.stdout)
    tree = run.to_xarray()
    assert tree["samples/outputs"].to_dataset().sizes["sample"] == 300
    assert run.reliability["seizure"].samples == 300


def test_api_accepts_counts_as_numbers(tmp_path, taichi_cpu):
    """samples=3e2 (a float) and samples="300" give the same file: both are the command line's 3e2."""
    a = ft.mc(**{**SMALL, "samples": 3e2, "seed": 7}, out=tmp_path / "a.h5", quiet=True, only="limit-states")
    b = ft.mc(**SMALL, out=tmp_path / "b.h5", quiet=True, only="limit-states")
    _same_file(a.path, b.path)


def test_reliability_matches_the_command(tmp_path, taichi_cpu):
    options = {"limit": "seizure", "method": "crude", "samples": "1500", "mu": "0.2", "steps": "40", "threads": "2"}
    cli_out = tmp_path / "cli.h5"
    done = cli("reliability", *_args(options), "--out", str(cli_out), "--quiet")
    assert done.returncode == 0, done.stderr
    run = ft.reliability(**options, out=tmp_path / "api.h5", quiet=True)
    _same_file(cli_out, run.path)
    assert run.converged and run.result.evaluations == 1500
    assert run.summary().splitlines()[0] == done.stdout.splitlines()[0]
    assert ft.open_result(run.path).summary() == run.summary().splitlines()[0]


def test_sensitivity_and_life_match_the_command(tmp_path, taichi_cpu):
    sobol = {"output": "seizure_torque", "samples": "16", "steps": "40", "bootstrap": "20", "threads": "2"}
    done = cli("sensitivity", *_args(sobol), "--out", str(tmp_path / "cli-s.h5"), "--quiet")
    assert done.returncode == 0, done.stderr
    run = ft.sensitivity(**sobol, out=tmp_path / "api-s.h5", quiet=True)
    _same_file(tmp_path / "cli-s.h5", run.path)
    assert _without_timing(run.summary())[:30] == _without_timing(done.stdout)[:30]
    life = {"samples": "32", "flights": "0,60000", "chunk": "16", "threads": "2"}
    sets = ["--set", "wear_life.rate_steps=8"]
    done = cli("life", *_args(life), *sets, "--out", str(tmp_path / "cli-l.h5"), "--quiet")
    assert done.returncode == 0, done.stderr
    run = ft.life(**life, set=["wear_life.rate_steps=8"], out=tmp_path / "api-l.h5", quiet=True)
    _same_file(tmp_path / "cli-l.h5", run.path)
    assert run.table.flights.tolist() == [0, 60000]
    assert "reliability" in run.to_xarray().children


@pytest.mark.parametrize(("command", "options", "call"), [
    ("mc", ["--samples", "1e5x"], lambda: ft.mc(samples="1e5x")),
    ("mc", ["--samples", "0"], lambda: ft.mc(samples=0)),
    ("mc", ["--mu", "1.5"], lambda: ft.mc(mu=1.5)),
    ("mc", ["--set", "friction.mu=1.5"], lambda: ft.mc(set={"friction.mu": 1.5})),
    ("mc", ["--set", "friction.muu=0.1"], lambda: ft.mc(set=["friction.muu=0.1"])),
    ("mc", ["--resume", "--force"], lambda: ft.mc(resume=True, force=True)),
    ("reliability", ["--limit", "seizure", "--method", "form", "--samples", "10"],
     lambda: ft.reliability(limit="seizure", method="form", samples=10)),
    ("reliability", ["--limit", "nope"], lambda: ft.reliability(limit="nope")),
    ("life", ["--flights", "10,5"], lambda: ft.life(flights="10,5")),
    ("sensitivity", ["--output", "nope", "--out", "x.h5"], lambda: ft.sensitivity(output="nope", out="x.h5")),
    ("design", ["--require", "seizure:pf<=2"], lambda: ft.design(require="seizure:pf<=2")),
    ("design", ["--require", "seizure:pf<=1e-6", "--front", "1e-5,x"],
     lambda: ft.design(require=["seizure:pf<=1e-6"], front="1e-5,x")),
    ("compare", ["--target", "no-such-table.csv"], lambda: ft.compare(target=["no-such-table.csv"])),
])
def test_same_errors_as_the_command(command, options, call):
    """The API raises the error whose message is the command's one line (after 'flaptaichi: error: ')."""
    if command == "reliability" and "form" in options:  # the command refuses earlier, naming the option only
        with pytest.raises(OptionError, match="--samples"):
            call()
        return
    done = cli(command, *options)
    assert done.returncode == 2, done.stderr
    with pytest.raises((OptionError, ConfigError, StoreError, TargetError)) as caught:
        call()
    assert done.stderr.strip() == f"flaptaichi: error: {caught.value}"


def test_load_config_layers_file_set_and_options(tmp_path):
    layer = tmp_path / "layer.toml"
    layer.write_text("[friction]\nmu = 0.2\n[wear]\ndelta = 0.004\n")
    cfg = ft.load_config(layer, set=["friction.mu=0.3", "mechanism.l3.tolerance=0.003"], steps="4e1")
    assert (cfg.friction.mu, cfg.wear.delta, cfg.mechanism.l3.tolerance, cfg.time.steps) == (0.3, 0.004, 0.003, 40)
    assert ft.load_config(layer, set=["friction.mu=0.3"], mu=0.1).friction.mu == 0.1  # the option over --set


def test_reliability_both_gives_each_limit_state_and_their_union(tmp_path, taichi_cpu):
    """--limit both: the series system's failures (crude, the draws of mc) are the samples where either limit state
    fails in an mc run of the same seed, counted from its per-sample outputs."""
    common = {"mu": 0.2, "set": {"limits.deflection_error_deg": 1.0}, "steps": 40, "threads": 2, "quiet": True}
    run = ft.reliability(limit="both", method="crude", samples=2000, out=tmp_path / "r.h5", **common)
    assert set(run.estimates) == {"deflection_accuracy", "seizure", "series"} and run.converged
    mc = ft.mc(samples=2000, only="limit-states", store="outputs", out=tmp_path / "mc.h5", **common)
    with h5py.File(mc.path, "r") as f:
        out = {name: f[f"samples/outputs/{name}"][()] for name in ("takeoff_deflection_error_deg", "seizure_torque",
                                                                     "status")}
    deflection = np.abs(out["takeoff_deflection_error_deg"]) > 1.0
    seizure = out["seizure_torque"] > 9.0
    assert not out["status"].any()
    for name, failed in (("deflection_accuracy", deflection), ("seizure", seizure), ("series", deflection | seizure)):
        assert run.estimates[name].diagnostics["failures"] == failed.sum() > 0, name
    assert (deflection & seizure).sum() < min(deflection.sum(), seizure.sum())  # the union is not a sum of copies
    assert set(run.to_xarray().children) == {"deflection_accuracy", "seizure", "series"}
    assert (tmp_path / "r-series.h5").exists()
    resumed = ft.reliability(limit="both", method="crude", samples=2000, out=tmp_path / "r.h5", resume=True, **common)
    assert [e.failure_probability for e in resumed.estimates.values()] == \
        [e.failure_probability for e in run.estimates.values()]  # finished files are read back, not recomputed
