"""numpy in and out: `sweep` against the CLI's CSV, `simulate_many` against the
engine one design at a time, broadcasting, threads, dtype and shape errors."""

import io
import math

import numpy as np
import pandas as pd
import pytest

import stickslip as ss
from conftest import ROOT

METRICS = ["freezing_time", "sticking_time", "slip_time", "period", "frequency", "peak_velocity",
           "stick_count", "velocity_margin", "stick_slip", "velocity_amplitude", "steady_sliding"]


def test_sweep_is_the_command_lines_csv(cli):
    run = cli("sweep", "problems/seed-sweep.toml")
    assert run.code == 0, run.stderr
    expected = pd.read_csv(io.StringIO(run.stdout))
    got = pd.DataFrame(ss.sweep(ss.load("problems/seed-sweep.toml")))
    assert list(got.columns) == list(expected.columns)
    assert len(got) == len(expected) > 100
    for column in expected.columns:
        if expected[column].dtype == bool:
            assert (got[column] == expected[column]).all(), column
        else:
            # The CSV holds 12 significant digits; empty cells are NaN in both.
            np.testing.assert_allclose(got[column], expected[column], rtol=1e-11, atol=0, equal_nan=True,
                                       err_msg=column)


def test_simulate_many_equals_simulate_on_a_grid():
    problem = ss.load("problems/seed-sample.toml")
    zeta = np.array([0.0, 0.05, 0.141, 0.2, 0.3])
    u = np.array([0.05, 0.1, 0.3])
    many = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=zeta[:, None], drive_velocity=u[None, :],
                            mu=0.1, static_ratio=1.5)
    assert set(many) == set(METRICS)
    for i, z in enumerate(zeta):
        for j, v in enumerate(u):
            one = ss.simulate(problem.with_(**{"system.damping_ratio": float(z), "system.drive_velocity": float(v)}))
            for name in METRICS:
                expected = one[name]
                got = many[name][i, j]
                if expected is None:
                    assert math.isnan(got), (name, z, v)
                elif isinstance(expected, bool):
                    assert bool(got) == expected, (name, z, v)
                else:
                    # The same engine on the same numbers: the same bits.
                    assert got == expected, (name, z, v)


def test_the_sample_design_is_the_published_one():
    # The reference paper's sample: freezing time 7.158 s, period 6.387 s.
    r = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1, static_ratio=1.5)
    assert r["freezing_time"].shape == ()
    assert abs(float(r["freezing_time"]) - 7.158096) < 1e-6
    assert abs(float(r["period"]) - 6.387456) < 1e-6
    assert r["stick_slip"].dtype == np.bool_ and bool(r["stick_slip"])
    assert r["stick_count"].dtype == np.int64


def test_alternative_forms_are_the_same_design():
    a = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1, static_ratio=1.5)
    c = 2 * 0.141 * math.sqrt(2.0)
    b = ss.simulate_many(mass=1.0, stiffness=2.0, damping=c, drive_velocity=0.1, kinetic_force=0.981,
                         static_force=1.4715)
    for name in ["period", "freezing_time", "sticking_time"]:
        assert float(a[name]) == pytest.approx(float(b[name]), rel=1e-12)
    g = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1, gravity=9.81,
                         static_ratio=1.5)
    assert float(g["period"]) == float(a["period"])


def test_broadcasting_shapes():
    r = ss.simulate_many(mass=np.ones((2, 1, 1)), stiffness=2.0, damping_ratio=np.linspace(0, 0.3, 3)[None, :, None],
                         drive_velocity=np.array([0.05, 0.1, 0.2, 0.4]), mu=0.1, static_ratio=1.5)
    assert all(r[name].shape == (2, 3, 4) for name in METRICS)
    np.testing.assert_array_equal(r["period"][0], r["period"][1])
    ints = ss.simulate_many(mass=[1, 2], stiffness=2, damping_ratio=0, drive_velocity=0.1, mu=0.1, static_ratio=1.5)
    assert ints["period"].shape == (2,)


def test_results_are_identical_for_any_thread_count():
    zeta = np.linspace(0.0, 0.4, 20001)
    kwargs = dict(mass=1.0, stiffness=2.0, damping_ratio=zeta, drive_velocity=0.1, mu=0.1, static_ratio=1.5)
    one = ss.simulate_many(**kwargs, threads=1)
    two = ss.simulate_many(**kwargs, threads=2)
    five = ss.simulate_many(**kwargs, threads=5)
    for name in METRICS:
        np.testing.assert_array_equal(one[name], two[name])
        np.testing.assert_array_equal(one[name], five[name])


def test_bad_elements_shapes_and_dtypes():
    base = dict(mass=1.0, stiffness=2.0, damping_ratio=0.1, drive_velocity=0.1, mu=0.1, static_ratio=1.5)
    with pytest.raises(ss.ProblemError) as raised:
        ss.simulate_many(**{**base, "mass": np.array([1.0, 2.0, -1.0, -2.0])})
    assert str(raised.value) == "simulate_many: element 2: system.mass = -1: must be a finite number > 0 (kg)"
    with pytest.raises(ss.ProblemError, match=r"element \(1, 0\): friction.static_ratio = 0.5"):
        ss.simulate_many(**{**base, "static_ratio": np.array([[1.5, 1.2], [0.5, 1.5]])})
    with pytest.raises(ss.ProblemError, match="do not broadcast together: mass \\(3,\\), stiffness \\(4,\\)"):
        ss.simulate_many(**{**base, "mass": np.ones(3), "stiffness": np.ones(4)})
    with pytest.raises(TypeError, match="damping_ratio must be numbers"):
        ss.simulate_many(**{**base, "damping_ratio": ["a", "b"]})
    with pytest.raises(ss.ProblemError, match="system.damping_ratio / system.damping"):
        ss.simulate_many(**base, damping=0.1)
    with pytest.raises(ss.ProblemError, match="system.mass"):
        ss.simulate_many(**{k: v for k, v in base.items() if k != "mass"})
    with pytest.raises(ss.ProblemError, match="damper"):
        ss.simulate_many(**base, damper="wall")
    with pytest.raises(ss.ProblemError, match="threads = 0"):
        ss.simulate_many(**base, threads=0)
    with pytest.raises(ss.ProblemError, match="at most 30000000"):
        ss.simulate_many(**{**base, "mass": np.broadcast_to(1.0, (20000, 10000))})
    with pytest.raises(TypeError):
        ss.simulate_many(1.0)


def test_sweep_refuses_an_override_of_an_axis_as_the_cli_does(cli):
    run = cli("sweep", "problems/seed-sweep.toml", "--set", "system.damping_ratio=0.3")
    assert run.code == 2
    with pytest.raises(ss.ProblemError) as raised:
        ss.sweep(ss.load("problems/seed-sweep.toml", set={"system.damping_ratio": 0.3}))
    assert str(raised.value) == run.python_message()


def test_ctrl_c_stops_a_long_call():
    import os
    import signal
    import threading
    import time

    kwargs = dict(mass=1.0, stiffness=2.0, drive_velocity=0.1, mu=0.1, static_ratio=1.5)
    start = time.perf_counter()
    ss.simulate_many(damping_ratio=np.linspace(0.0, 1.0, 10**6), **kwargs)
    million = time.perf_counter() - start
    zeta = np.linspace(0.0, 1.0, 2 * 10**7)  # 20 times that
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        ss.simulate_many(damping_ratio=zeta, **kwargs)
    timer.join()
    # A signal pending at the end of a finished call would raise too: the call
    # stopped at a batch, well before the 20 million designs were done.
    assert time.perf_counter() - start < 0.5 + 8 * million


def test_masked_arrays_are_refused():
    masked = np.ma.masked_array([1.0, 2.0], mask=[False, True])
    with pytest.raises(TypeError, match="masked array"):
        ss.simulate_many(mass=masked, stiffness=2.0, damping_ratio=0.1, drive_velocity=0.1, mu=0.1, static_ratio=1.5)


def test_ctrl_c_stops_a_long_sweep():
    import os
    import signal
    import threading
    import time

    def swept(steps):
        axis = {"from": 0.0, "to": 1.0, "steps": steps}
        return ss.load("problems/seed-sample.toml", set={"sweep.system.damping_ratio": axis})

    start = time.perf_counter()
    ss.sweep(swept(10**5))
    tenth = time.perf_counter() - start
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        ss.sweep(swept(4 * 10**6))  # 40 times the first
    timer.join()
    assert time.perf_counter() - start < 0.3 + 10 * tenth


def test_designs_checked_one_by_one_where_the_box_has_a_bad_corner():
    # Each design has F_s ≥ F_c, but the box they span has a corner with F_s < F_c:
    # no proof from the corners, so each design is checked, and all are computed.
    kinetic = np.array([1.0, 2.0, 1.2])
    static = np.array([1.5, 2.5, 1.3])
    r = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.1, drive_velocity=0.1, kinetic_force=kinetic,
                         static_force=static)
    p = ss.load("problems/seed-sample.toml")
    for k in range(3):
        one = ss.simulate(p.with_(**{"friction.kinetic_force": float(kinetic[k]), "friction.static_force": float(static[k]),
                                     "system.damping_ratio": 0.1}))
        for name in ["period", "sticking_time", "freezing_time", "velocity_margin"]:
            expected = one[name]
            assert math.isnan(r[name][k]) if expected is None else r[name][k] == expected, (name, k)
