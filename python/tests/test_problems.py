"""Problems: loading, overrides, TOML in and out, and errors with the CLI's message."""

import pytest

import stickslip as ss
from conftest import ROOT


def test_with_is_the_set_flag(cli):
    run = cli("simulate", "problems/seed-sample.toml", "--set", "system.mass=2.0", "--format", "json")
    p = ss.load("problems/seed-sample.toml").with_(**{"system.mass": 2.0})
    assert ss.simulate(p) == run.json()
    assert ss.simulate(ss.load("problems/seed-sample.toml", set={"system.mass": 2.0})) == run.json()
    assert "system.mass=2.0" in repr(p)


def test_toml_round_trip():
    for name in ["seed-sample.toml", "design-slideway.toml", "seed-sweep.toml"]:
        p = ss.load(f"problems/{name}").with_(**{"system.damping_ratio": 0.2})
        again = ss.Problem.from_toml(p.to_toml())
        assert ss.simulate(again) == ss.simulate(p)
    text = (ROOT / "problems" / "min-damping.toml").read_text()
    assert ss.min_damping(ss.Problem.from_toml(text)) == ss.min_damping(ss.load("problems/min-damping.toml"))


def test_errors_are_the_command_lines(cli, tmp_path):
    cases = [
        {"system.mass": -1},
        {"system.damping_ratio": float("nan")},
        {"friction.static_ratio": 0.9},
        {"friction.model": "coulomb"},
        {"system.masss": 1.0},
    ]
    for fields in cases:
        ((path, value),) = fields.items()
        written = {float: repr, int: str, str: lambda s: f'"{s}"'}[type(value)](value)
        if written == "nan":
            written = "nan"
        run = cli("simulate", "problems/seed-sample.toml", "--set", f"{path}={written}")
        assert run.code == 2, run.stderr
        with pytest.raises(ss.ProblemError) as raised:
            ss.simulate(ss.load("problems/seed-sample.toml", set=fields))
        assert str(raised.value) == run.message(), fields
        assert isinstance(raised.value, ValueError)


def test_a_bad_file_is_a_problem_error_with_the_cli_message(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[system]\nmass = \n")
    run = cli("simulate", bad)
    with pytest.raises(ss.ProblemError) as raised:
        ss.load(str(bad))
    assert str(raised.value) == run.message()
    with pytest.raises(ss.ProblemError):
        ss.Problem.from_toml("[system\n")


def test_io_failures_are_os_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        ss.load(str(tmp_path / "missing.toml"))
    with pytest.raises(OSError):
        ss.load(str(tmp_path))
    blocked = tmp_path / "file"
    blocked.write_text("x")
    with pytest.raises(OSError):
        ss.report(ss.load("problems/guideline-report.toml"), out=str(blocked / "report"))


def test_special_files_are_not_replaced(tmp_path):
    import os

    out = tmp_path / "report"
    out.mkdir()
    os.mkfifo(out / "report.md")
    with pytest.raises(ss.ProblemError, match="special file"):
        ss.report(ss.load("problems/guideline-report.toml"), out=str(out))
    assert sorted(p.name for p in out.iterdir()) == ["report.md"]
    os.symlink("/dev/null", out / "report.html")
    with pytest.raises(ss.ProblemError):
        ss.report(ss.load("problems/guideline-report.toml"), out=str(out))


def test_results_are_plain_python_objects():
    import json

    answer = ss.design(ss.load("problems/design-slideway.toml"))
    json.dumps(answer)
    assert isinstance(ss.margin(ss.load("problems/seed-sample.toml")), float)
    assert ss.margin(ss.load("problems/seed-sample.toml")) == pytest.approx(
        ss.simulate(ss.load("problems/seed-sample.toml"))["velocity_margin"], rel=1e-12)


def test_unknown_then_is_refused():
    with pytest.raises(ss.ProblemError, match="then"):
        ss.identify(ss.load("problems/identify-rig.toml"), then="sweep")


def test_a_problem_pickles_with_its_overrides():
    import pickle

    p = ss.load("problems/seed-sample.toml", set={"system.damping_ratio": 0.2})
    again = pickle.loads(pickle.dumps(p))
    assert repr(again) == repr(p)
    assert ss.simulate(again) == ss.simulate(p)
