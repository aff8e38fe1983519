"""Every query of the package against the command line's JSON, on every shipped
problem file: the same dict where the CLI answers, the same message where it
refuses (exit 2 → ProblemError)."""

import math

import pytest

import stickslip as ss
from conftest import ROOT, problem_files

# (command-line arguments after the file, the package's call, the sections a file needs)
QUERIES = [
    ("simulate", [], lambda p: ss.simulate(p), None),
    ("min-damping", [], lambda p: ss.min_damping(p), "[design]"),
    ("design", [], lambda p: ss.design(p), "[[design.vary]]"),
    ("safe-region", [], lambda p: ss.safe_region(p), None),
    ("compare", [], lambda p: ss.compare(p), None),
    ("identify", [], lambda p: ss.identify(p), "[measurement]"),
    ("risk", [], lambda p: ss.risk(p), "[uncertainty]"),
]


def cases():
    for path in problem_files():
        text = path.read_text()
        for command, args, call, needs in QUERIES:
            if needs is None or needs in text:
                yield pytest.param(path, command, args, call, id=f"{path.stem}-{command}")


def same(a, b):
    """Equal JSON values (NaN is not in JSON; floats are the same bits)."""
    assert a == b


@pytest.mark.parametrize("path,command,args,call", list(cases()))
def test_the_package_answers_as_the_command_line(cli, path, command, args, call):
    relative = path.relative_to(ROOT)
    run = cli(command, relative, *args, "--format", "json")
    problem = ss.load(str(relative))
    if run.code == 2:
        with pytest.raises(ss.ProblemError) as raised:
            call(problem)
        assert str(raised.value) == run.message()
    else:
        # exit 1 is an answer printed but unverified: the dict says so in its status.
        assert run.code in (0, 1), run.stderr
        same(call(problem), run.json())


def test_every_shipped_problem_is_covered():
    assert len(list(cases())) >= 2 * len(problem_files())


def test_min_damping_prints_the_same_numbers_as_the_readme_says(cli):
    run = cli("min-damping", "problems/min-damping.toml", "--format", "json")
    answer = ss.min_damping(ss.load("problems/min-damping.toml"))
    assert answer == run.json()
    assert answer["status"] == "optimal"
    assert math.isclose(answer["damping_ratio"], 0.24720375, rel_tol=1e-7)


def test_a_margin_argument_is_the_flag(cli):
    run = cli("min-damping", "problems/min-damping.toml", "--margin", "0.1", "--format", "json")
    assert ss.min_damping(ss.load("problems/min-damping.toml"), margin=0.1) == run.json()
    bad = cli("min-damping", "problems/min-damping.toml", "--margin", "1.5")
    assert bad.code == 2
    with pytest.raises(ss.ProblemError) as raised:
        ss.min_damping(ss.load("problems/min-damping.toml"), margin=1.5)
    # The CLI names its flag, the package its argument.
    assert str(raised.value) == bad.message().replace("--margin", "margin")


def test_safe_region_axes(cli):
    for axes in (["--x", "system.drive_velocity"], ["--x", "friction.static_ratio", "--y", "system.damping_ratio"]):
        run = cli("safe-region", "problems/safe-region.toml", *axes, "--format", "json")
        kwargs = {axes[k][2:]: axes[k + 1] for k in range(0, len(axes), 2)}
        assert ss.safe_region(ss.load("problems/safe-region.toml"), **kwargs) == run.json()


def test_compare_with_models(cli):
    run = cli("compare", "problems/lugre-1995.toml", "--models", "lugre,stiction", "--format", "json")
    assert ss.compare(ss.load("problems/lugre-1995.toml"), models=["lugre", "stiction"]) == run.json()
    with pytest.raises(ss.ProblemError, match="coulomb"):
        ss.compare(ss.load("problems/lugre-1995.toml"), models=["coulomb"])


def test_identify_then_and_out(cli, tmp_path):
    run = cli("identify", "problems/identify-rig.toml", "--then", "min-damping", "--format", "json")
    out = tmp_path / "fitted"
    answer = ss.identify(ss.load("problems/identify-rig.toml"), then="min-damping", out=out)
    assert answer == run.json()
    assert sorted(p.name for p in out.iterdir()) == ["fit.csv", "fit.svg", "identified.toml"]
    # The identified problem re-simulated gives the metrics the answer printed.
    identified = ss.load(out / "identified.toml")
    assert ss.simulate(identified)["period"] == pytest.approx(answer["identify"]["metrics"]["period"], rel=1e-9)


def test_the_report_is_the_command_lines(cli, tmp_path):
    # The report quotes the command that made it, so both write to the same path.
    out = tmp_path / "report"
    assert cli("report", "problems/guideline-report.toml", "--out", out).code == 0
    written = {p.name: p.read_bytes() for p in out.iterdir()}
    for p in out.iterdir():
        p.unlink()
    out.rmdir()
    paths = ss.report(ss.load("problems/guideline-report.toml"), out=str(out))
    assert sorted(paths) == sorted(str(out / name) for name in written)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == written


def test_series_is_the_command_lines_csv(cli, tmp_path):
    import numpy as np

    csv = tmp_path / "series.csv"
    assert cli("simulate", "problems/seed-sample.toml", "--series", csv).code == 0
    rows = [line.split(",") for line in csv.read_text().splitlines()[1:]]
    s = ss.series(ss.load("problems/seed-sample.toml"))
    assert len(s["t"]) == len(rows)
    for k, name in enumerate(["t", "x", "v", "friction"]):
        np.testing.assert_allclose(s[name], [float(r[k]) for r in rows], rtol=1e-11, atol=1e-300)
    assert list(s["mode"]) == [r[4] for r in rows]
    finer = ss.series(ss.load("problems/seed-sample.toml"), step=0.001)
    assert len(finer["t"]) > 5 * len(s["t"])
