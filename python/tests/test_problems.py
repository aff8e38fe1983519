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
        assert str(raised.value) == run.python_message(), fields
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
    # An output directory that cannot be made is the user's path to change, as for the CLI.
    blocked = tmp_path / "file"
    blocked.write_text("x")
    with pytest.raises(ss.ProblemError, match="a directory this run can create"):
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


def test_hostile_arguments_are_refused_clearly(cli, tmp_path):
    p = ss.load("problems/seed-sample.toml")
    with pytest.raises(ss.ProblemError, match="not a parameter path"):
        p.with_(**{"system.mass=3.0 #": 1})
    with pytest.raises(ss.ProblemError, match="at least one friction model"):
        ss.compare(p, models=[])
    with pytest.raises(ss.ProblemError, match="a directory path"):
        ss.report(ss.load("problems/guideline-report.toml"), out="")
    with pytest.raises(ss.ProblemError, match="at most 16777216 bytes"):
        ss.Problem.from_toml("#" * (16 * 2**20 + 1))
    run = cli("simulate", "problems/seed-sample.toml", "--set", "simulation.output_step=nan", "--series", tmp_path / "s.csv")
    with pytest.raises(ss.ProblemError) as raised:
        ss.series(p, step=float("nan"))
    assert str(raised.value) == run.message().replace("--set simulation.output_step=nan", "step=nan")
    for threads in (True, 0, -1, 10**30, 2.5):
        with pytest.raises(ss.ProblemError, match="threads = .*: must be a whole number from 1 to"):
            ss.sweep(ss.load("problems/seed-sweep.toml"), threads=threads)


def test_concurrent_reports_into_one_directory(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    p = ss.load("problems/guideline-report.toml")
    out = str(tmp_path / "report")
    with ThreadPoolExecutor(4) as pool:
        written = list(pool.map(lambda _: ss.report(p, out=out), range(4)))
    assert all(w == written[0] for w in written)
    assert sorted(x.name for x in (tmp_path / "report").iterdir()) == sorted(
        x.rsplit("/", 1)[1] for x in written[0])


def test_text_that_is_not_unicode_is_a_problem_error():
    lone = "\ud800"
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        ss.Problem.from_toml(f'title = "{lone}"')
    p = ss.load("problems/seed-sample.toml")
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        p.with_(**{f"system.{lone}": 1.0})
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        p.with_(title=lone)
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        ss.load(f"problems/{lone}.toml")
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        ss.safe_region(p, x=lone)
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        ss.compare(p, models=[lone])
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        ss.report(ss.load("problems/guideline-report.toml"), out=lone)
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        ss.identify(ss.load("problems/identify-summary.toml"), then=lone)
    with pytest.raises(ss.ProblemError, match="not Unicode text"):
        ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.1, drive_velocity=0.1, mu=0.1,
                         static_ratio=1.5, damper=lone)


def test_models_must_be_a_list_of_distinct_model_names():
    p = ss.load("problems/compare-models.toml")
    with pytest.raises(ss.ProblemError, match=r'models = \'stiction\': a list of friction model names'):
        ss.compare(p, models="stiction")
    with pytest.raises(ss.ProblemError, match="models: 1 is not a friction model"):
        ss.compare(p, models=[1])
    with pytest.raises(ss.ProblemError, match="stiction is named twice"):
        ss.compare(p, models=["stiction", "stiction"])
    assert ss.compare(p, models=("stiction",)) == ss.compare(p, models=["stiction"])


def test_problems_with_the_same_text_and_overrides_are_equal():
    a, b = ss.load("problems/seed-sample.toml"), ss.load("problems/seed-sample.toml")
    assert a == b and hash(a) == hash(b)
    assert len({a, b}) == 1
    assert a.with_(**{"system.mass": 2.0}) == b.with_(**{"system.mass": 2.0})
    assert a != a.with_(**{"system.mass": 2.0})
    assert a != ss.load("problems/min-damping.toml")
    assert a != "problems/seed-sample.toml"


def test_a_number_beyond_a_double_is_refused_in_short_form():
    p = ss.load("problems/seed-sample.toml")
    with pytest.raises(ss.ProblemError) as raised:
        p.with_(**{"system.mass": 10**400})
    message = str(raised.value)
    assert message.startswith("system.mass = 1e400: must be a number within a double's range"), message
    assert len(message) < 200, message
    with pytest.raises(ss.ProblemError, match=r"system.mass = -1.234e400"):
        p.with_(**{"system.mass": -1234 * 10**397})
    with pytest.raises(ss.ProblemError, match=r"sweep.system.mass\[1\] = 1e400"):
        p.with_(**{"sweep.system.mass": [1.0, 10**400]})
    # Python 3.11 on refuses to write it out (more than 4300 digits); earlier ones write it.
    with pytest.raises(ss.ProblemError, match="system.mass = (an integer of about 5001 digits|1e5000):"):
        p.with_(**{"system.mass": 10**5000})
    with pytest.raises(ss.ProblemError, match="threads = 1e400"):
        ss.sweep(ss.load("problems/seed-sweep.toml"), threads=10**400)


def test_a_bad_override_is_refused_at_load_with_the_cli_message_in_python_words(cli):
    run = cli("simulate", "problems/seed-sample.toml", "--set", "system.mass=-1")
    assert run.code == 2
    with pytest.raises(ss.ProblemError) as raised:
        ss.load("problems/seed-sample.toml", set={"system.mass": -1})
    assert str(raised.value) == run.python_message()
    assert str(raised.value).startswith('set={"system.mass": -1}: system.mass = -1: must be')
    assert "--set" not in str(raised.value)
    with pytest.raises(ss.ProblemError) as raised:
        ss.load("problems/seed-sample.toml").with_(**{"system.mass": -1})
    assert str(raised.value) == run.python_message()
