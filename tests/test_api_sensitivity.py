"""`flaptaichi sensitivity` is a thin wrapper over flaptaichi.api.sensitivity: the same numbers, files, printed lines
and refusals for the same arguments; `--limit both` gives each limit state's table as a single-limit run does."""
from __future__ import annotations

import h5py
import numpy as np
import pytest
from test_api import _args, _same_file

import flaptaichi as ft
from flaptaichi.cli.app import click_command
from flaptaichi.model.keys import with_sets
from flaptaichi.model.options import OptionError
from flaptaichi.run.montecarlo import RunSpec
from flaptaichi.studies.mc_job import run_mc

LIMITS = ("deflection_accuracy", "seizure")


def _command(capsys, *args: str) -> tuple[int, list[str], list[str]]:
    """The command line in this process: (exit code, stdout lines, stderr lines)."""
    code = click_command().main(["sensitivity", *args], prog_name="flaptaichi", standalone_mode=False)
    captured = capsys.readouterr()
    return code or 0, captured.out.splitlines(), captured.err.strip().splitlines()


def _untimed(lines: list[str]) -> list[str]:
    """The lines without the run's wall time and the paths written."""
    return [line for line in lines if "evaluations/s" not in line and not line.startswith("wrote")]


@pytest.fixture(scope="module")
def worn_mc(tmp_path_factory, taichi_cpu, small_config):
    """Wear 0.012 m, mu = 0.19: both limit states fail often in 600 samples."""
    path = tmp_path_factory.mktemp("api-sens") / "mc.h5"
    run_mc(RunSpec(small_config.with_values(wear=0.012, mu=0.19), samples=600, seed=4, chunk=256, family=0,
                   threads=2), path)
    return path


@pytest.fixture(scope="module")
def one_sided_mc(tmp_path_factory, taichi_cpu, small_config):
    """As worn_mc, with a deflection threshold of 20 deg: seizure fails often, deflection accuracy never."""
    cfg = with_sets(small_config.with_values(wear=0.012, mu=0.19), ["limits.deflection_error_deg=20"])
    path = tmp_path_factory.mktemp("api-sens") / "one-sided.h5"
    run_mc(RunSpec(cfg, samples=600, seed=4, chunk=256, family=0, threads=2), path)
    return path


@pytest.fixture(scope="module")
def overlapping_mc(tmp_path_factory, taichi_cpu, small_config):
    """Wear 0.006 m, mu = 0.19, deflection threshold 1 deg: in 1000 samples (seed 4) 70 deflection failures, 35
    seizures, 31 of them both: neither failure set holds the other."""
    cfg = with_sets(small_config.with_values(wear=0.006, mu=0.19), ["limits.deflection_error_deg=1.0"])
    path = tmp_path_factory.mktemp("api-sens") / "overlapping.h5"
    run_mc(RunSpec(cfg, samples=1000, seed=4, chunk=256, family=0, threads=2), path)
    return path


def test_sobol_files_and_lines_are_the_commands(tmp_path, capsys, taichi_cpu):
    options = {"output": "seizure_torque", "samples": "16", "steps": "40", "bootstrap": "20", "threads": "2",
               "seed": "3", "sequence": "sobol"}
    code, out, err = _command(capsys, *_args(options), "--out", str(tmp_path / "cli.h5"), "--quiet")
    assert code == 0, err
    run = ft.sensitivity(**options, out=tmp_path / "api.h5", quiet=True)
    _same_file(tmp_path / "cli.h5", run.path)
    assert _untimed(run.summary().splitlines()) == _untimed(out)  # every line, the table and the convergence check
    assert any(line.startswith("convergence check: ") for line in out)
    assert run.stable == bool(run.sobol.stable[0])
    assert not (tmp_path / "api.h5.partial").exists()  # the checkpoint of the finished blocks is gone


def test_reliability_files_and_lines_are_the_commands(tmp_path, capsys, worn_mc):
    args = ["--reliability", str(worn_mc), "--limit", "seizure", "--scale", "l2=0.5"]
    code, out, err = _command(capsys, *args, "--out", str(tmp_path / "cli.h5"))
    assert code == 0, err
    run = ft.sensitivity(reliability=worn_mc, limit="seizure", scale="l2=0.5", out=tmp_path / "api.h5")
    _same_file(tmp_path / "cli.h5", run.path)
    assert _untimed(run.summary().splitlines()) == _untimed(out)
    assert run.complete and set(run.studies) == {"seizure"} and run.to_xarray()["seizure"]["elasticity"].size == 22


def test_limit_both_gives_each_limit_state_as_its_single_run(tmp_path, capsys, worn_mc):
    """One table and one file (PATH-<limit>.h5, as reliability --limit both) per limit state, each the same
    numbers, file and lines as `--limit <that one>`."""
    both = ft.sensitivity(reliability=worn_mc, limit="both", out=tmp_path / "both.h5")
    assert both.complete and list(both.studies) == [*LIMITS, "series"]
    lines = []
    for name in LIMITS:
        single = ft.sensitivity(reliability=worn_mc, limit=name, out=tmp_path / f"{name}.h5")
        assert both.files[name] == tmp_path / f"both-{name}.h5"
        _same_file(single.path, both.files[name])
        assert both.studies[name].score.elasticity.tolist() == single.study.score.elasticity.tolist()
        assert (tmp_path / f"both-{name}.csv").read_text() == (tmp_path / f"{name}.csv").read_text()
        assert (tmp_path / f"both-{name}.md").read_text() == (tmp_path / f"{name}.md").read_text()
        lines += _untimed(single.summary().splitlines())
    assert _untimed(both.summary().splitlines())[:len(lines)] == lines
    assert set(both.to_xarray().children) == {*LIMITS, "series"}
    code, out, err = _command(capsys, "--reliability", str(worn_mc), "--limit", "both", "--out",
                              str(tmp_path / "cli.h5"))
    assert code == 0, err
    assert _untimed(out) == _untimed(both.summary().splitlines())
    for name in (*LIMITS, "series"):
        _same_file(both.files[name], tmp_path / f"cli-{name}.h5")
    with h5py.File(both.files["seizure"]) as f:
        assert f.attrs["limit"] == "seizure" and list(f) == ["input", "seizure"]


def test_the_series_table_is_the_union_of_the_same_samples(overlapping_mc):
    """Score-function estimators are linear in the failure indicator, and I_series = I_d + I_s - I_d I_s on the
    same samples: the series table is the two tables minus that of the joint failures, to rounding; its Pf is the
    file's count of samples where either fails."""
    from flaptaichi.model.limit_states import LIMIT_STATES
    from flaptaichi.model.sampling import input_space
    from flaptaichi.reliability import crude
    from flaptaichi.sensitivity.score import score_sensitivities
    from flaptaichi.storage import store

    run = ft.sensitivity(reliability=overlapping_mc, limit="both", scale="l2=0.8")
    result = store.read_mc(overlapping_mc)
    cfg = result.config
    flags = {name: crude.counted(LIMIT_STATES[name].failed(result.outputs, cfg), result.status, cfg.limits)
             for name in LIMITS}
    (d, valid), (s, _) = flags["deflection_accuracy"], flags["seizure"]
    space = input_space(cfg)
    u = space.to_u({name: result.inputs[name][valid] for name in space.names})
    joint = score_sensitivities(u, (d & s)[valid], space.sigmas, space.names, "joint")
    series, parts = run.studies["series"].score, [run.studies[name].score for name in LIMITS]
    assert 0 < (d & s)[valid].sum() < min(d[valid].sum(), s[valid].sum())  # the union is not a sum of copies
    assert series.failure_probability == pytest.approx(np.mean((d | s)[valid]), rel=1e-12)
    for field in ("d_mean", "d_sigma"):
        np.testing.assert_allclose(getattr(series, field), getattr(parts[0], field) + getattr(parts[1], field)
                                   - getattr(joint, field), rtol=1e-9, atol=1e-12)
    assert run.studies["series"].design_points == () and run.studies["series"].what_if is not None
    assert any(line.startswith("(series system: ") for line in run.lines)
    # widened beyond sqrt(2): a common-random-number rerun, both limit states from one launch per chunk; on the
    # same samples the series system fails wherever either limit state does
    from flaptaichi.sensitivity.from_result import RERUN

    wide = ft.sensitivity(reliability=overlapping_mc, limit="both", scale="l2=2")
    reruns = {name: study.what_if for name, study in wide.studies.items()}
    assert {w.method for w in reruns.values()} == {RERUN}
    failures = {name: w.result.diagnostics["failures"] for name, w in reruns.items()}
    assert max(failures["deflection_accuracy"], failures["seizure"]) < failures["series"] < \
        failures["deflection_accuracy"] + failures["seizure"]


def test_limit_both_with_too_few_failures_for_one_says_so_and_exits_1(tmp_path, capsys, one_sided_mc):
    code, out, err = _command(capsys, "--reliability", str(one_sided_mc), "--limit", "both", "--out",
                              str(tmp_path / "s.h5"))
    assert code == 1, err
    skipped = [line for line in out if line.startswith("deflection_accuracy: no table: ")]
    assert len(skipped) == 1 and "0 failures in 600 samples" in skipped[0] and "nan" not in "".join(out)
    assert (tmp_path / "s-seizure.h5").exists() and not (tmp_path / "s-deflection_accuracy.h5").exists()
    run = ft.sensitivity(reliability=one_sided_mc, limit="both")
    assert not run.complete and list(run.studies) == ["seizure", "series"] and "deflection_accuracy" in run.skipped
    single = ft.sensitivity(reliability=one_sided_mc, limit="seizure")
    np.testing.assert_array_equal(run.studies["seizure"].score.d_sigma, single.study.score.d_sigma)
    # no deflection failure: the series system fails exactly where seizure does
    np.testing.assert_array_equal(run.studies["series"].score.d_sigma, single.study.score.d_sigma)
    with pytest.raises(OptionError, match="--limit deflection_accuracy: 0 failures in 600 samples"):
        ft.sensitivity(reliability=one_sided_mc, limit="deflection_accuracy")


@pytest.fixture(scope="module")
def outputs_only_mc(tmp_path_factory, taichi_cpu, small_config):
    path = tmp_path_factory.mktemp("api-sens") / "outputs.h5"
    run_mc(RunSpec(small_config, samples=40, chunk=40, only="limit-states", store="outputs", threads=2), path)
    return path


def test_the_api_refuses_what_the_command_refuses(tmp_path, capsys, outputs_only_mc, worn_mc):
    """Each refusal is one line, exit 2 on the command line, and the same message raised by the API; nothing is
    written (the refusals the command gained in issues 23 and 26 included)."""
    still = [f"mechanism.{k}.tolerance=0" for k in ("l1", "l2", "l3", "l4", "l5", "w1", "w2", "w3", "alpha_deg",
                                                      "aero_load")] + ["clearance.tolerance=0"]
    out = str(tmp_path / "s.h5")
    cases = [
        (["--reliability", str(outputs_only_mc), "--limit", "seizure"],
         dict(reliability=outputs_only_mc, limit="seizure"), "holds no per-sample inputs"),
        (["--reliability", str(worn_mc), "--limit", "seizure", "--resume"],
         dict(reliability=worn_mc, limit="seizure", resume=True), "--resume: not used with --reliability"),
        (["--reliability", str(worn_mc), "--limit", "seizure", "--scheduler", "local:2"],
         dict(reliability=worn_mc, limit="seizure", scheduler="local:2"), "--scheduler = 'local:2': not used"),
        (["--reliability", str(worn_mc), "--limit", "seizure", "--scale", "l2=1e300"],
         dict(reliability=worn_mc, limit="seizure", scale="l2=1e300"), "allowed factors"),
        (["--reliability", str(worn_mc), "--limit", "series"], dict(reliability=worn_mc, limit="series"),
         "--limit = 'series'"),
        (["--output", "seizure_torque", "--samples", "0", "--out", out],
         dict(output="seizure_torque", samples=0, out=out), "--samples = '0'"),
        (["--output", "seizure_torque", "--bootstrap", "0", "--out", out],
         dict(output="seizure_torque", bootstrap=0, out=out), "--bootstrap = '0'"),
        (["--output", "seizure_torque", "--resume", "--force", "--out", out],
         dict(output="seizure_torque", resume=True, force=True, out=out), "--resume and --force"),
        (["--output", "seizure_torque", "--scheduler", "local:0", "--out", out],
         dict(output="seizure_torque", scheduler="local:0", out=out), "--scheduler"),
        ([a for s in still for a in ("--set", s)] + ["--output", "seizure_torque", "--out", out],
         dict(output="seizure_torque", set=still, out=out), "no random input"),
    ]
    for args, kwargs, needle in cases:
        code, _, err = _command(capsys, *args)
        assert code == 2 and len(err) == 1 and needle in err[0], (args, code, err)
        with pytest.raises(Exception) as caught:
            ft.sensitivity(**kwargs)
        assert err[0] == f"flaptaichi: error: {caught.value}", args
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_sobol_run_is_one_line_and_resumes_to_the_same_file(tmp_path, capsys, monkeypatch,
                                                                           taichi_cpu):
    """Ctrl-C after two of four blocks of base rows: exit 130 and one line; the same command refuses to start
    over it; with --resume it finishes the file an uninterrupted run writes."""
    import contextlib

    from flaptaichi import progress

    options = {"output": "takeoff_deflection_error_deg", "samples": "32", "chunk": "8", "steps": "40",
               "bootstrap": "20", "threads": "2"}
    args = [*_args(options), "--out", str(tmp_path / "cli.h5"), "--quiet"]
    real_bar = progress.bar

    @contextlib.contextmanager
    def interrupted_bar(total, quiet):
        arrived = []

        def advance(n):
            arrived.append(n)
            if len(arrived) == 2:
                raise KeyboardInterrupt
        yield advance

    monkeypatch.setattr(progress, "bar", interrupted_bar)
    code, _, err = _command(capsys, *args)
    assert code == 130 and len(err) == 1 and err[0].startswith("flaptaichi: error: interrupted: finished blocks "
                                                               "are kept in "), err
    assert "--resume" in err[0] and not (tmp_path / "cli.h5").exists()
    monkeypatch.setattr(progress, "bar", real_bar)
    code, _, err = _command(capsys, *args)
    assert code == 2 and "an interrupted run exists" in err[0], err
    code, _, err = _command(capsys, *args, "--resume")
    assert code == 0, err
    run = ft.sensitivity(**options, out=tmp_path / "api.h5", quiet=True)
    _same_file(run.path, tmp_path / "cli.h5")
    assert not (tmp_path / "cli.h5.partial").exists()
