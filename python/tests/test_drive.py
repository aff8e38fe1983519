"""A motor drive through the package: `load` of a file with [drive], its `simulate`,
`series` and `sweep` against the command line, and `simulate_many` with the drive's
keys against `simulate` design by design."""

import math

import numpy as np
import pytest

import stickslip as ss
from conftest import ROOT

MOTOR = ROOT / "tests" / "browser" / "seed-motor.toml"
DRIVE_METRICS = ["severity", "motor_speed_amplitude", "peak_motor_torque", "sliding_mode_damping"]


def test_simulate_of_a_motor_file_is_the_command_lines(cli):
    run = cli("simulate", MOTOR, "--format", "json")
    assert run.code == 0, run.stderr
    got = ss.simulate(ss.load(MOTOR))
    assert got == run.json()
    assert set(DRIVE_METRICS) <= set(got)
    assert set(DRIVE_METRICS).isdisjoint(ss.simulate(ss.load(ROOT / "problems" / "seed-sample.toml")))


def test_series_of_a_motor_file_has_the_motor_columns_of_the_csv(cli, tmp_path):
    csv = tmp_path / "series.csv"
    assert cli("simulate", MOTOR, "--series", csv).code == 0
    lines = csv.read_text().splitlines()
    assert lines[0] == "t,x,v,friction_force,mode,motor_speed,motor_torque"
    rows = [line.split(",") for line in lines[1:]]
    s = ss.series(ss.load(MOTOR))
    assert list(s) == ["t", "x", "v", "friction", "mode", "motor_speed", "motor_torque"]
    for k, name in [(0, "t"), (1, "x"), (2, "v"), (3, "friction"), (5, "motor_speed"), (6, "motor_torque")]:
        np.testing.assert_allclose(s[name], [float(r[k]) for r in rows], rtol=1e-11, atol=1e-300, err_msg=name)
    assert list(s["mode"]) == [r[4] for r in rows]


def test_simulate_many_with_a_motor_equals_simulate_design_by_design():
    problem = ss.load(MOTOR)
    kp = np.array([20.0, 60.0])
    ki = np.array([0.0, 300.0, 900.0])
    many = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1,
                            static_ratio=1.5, drive_inertia=0.5, drive_kp=kp[:, None], drive_ki=ki[None, :])
    assert all(many[name].shape == (2, 3) for name in many)
    for i, p in enumerate(kp):
        for j, q in enumerate(ki):
            one = ss.simulate(problem.with_(**{"drive.kp": float(p), "drive.ki": float(q)}))
            assert set(one) == set(many), (p, q)
            for name, expected in one.items():
                got = many[name][i, j]
                if expected is None:
                    assert math.isnan(got), (name, p, q)
                elif isinstance(expected, bool):
                    assert bool(got) == expected, (name, p, q)
                else:
                    # The same engine on the same numbers: the same bits.
                    assert got == expected, (name, p, q)


def test_simulate_many_takes_a_torque_limit_and_leaves_the_ideal_drive_as_it_was():
    ideal = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1,
                             static_ratio=1.5)
    assert set(DRIVE_METRICS).isdisjoint(ideal)
    # The free motor's peak in the cycle is 1.4728 N: a limit of 1.4725 N holds it.
    limited = ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1,
                               static_ratio=1.5, drive_inertia=0.5, drive_kp=60.0, drive_ki=900.0,
                               drive_torque_limit=[1.4725, 8.0])
    for k, limit in enumerate([1.4725, 8.0]):
        one = ss.simulate(ss.load(MOTOR, set={"drive.torque_limit": limit}))
        assert float(limited["peak_motor_torque"][k]) == one["peak_motor_torque"]
    assert float(limited["peak_motor_torque"][0]) <= 1.4725 < float(limited["peak_motor_torque"][1])


@pytest.mark.parametrize("given,named", [
    ({"drive_kp": 60.0}, "drive_kp without drive_inertia, drive_ki"),
    ({"drive_inertia": 0.5, "drive_kp": 60.0}, "drive_inertia, drive_kp without drive_ki"),
    ({"drive_torque_limit": 3.0}, "drive_torque_limit without drive_inertia, drive_kp, drive_ki"),
])
def test_a_partial_motor_is_refused(given, named):
    with pytest.raises(ss.ProblemError) as raised:
        ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1,
                         static_ratio=1.5, **given)
    assert str(raised.value).startswith(f"simulate_many: {named}: a motor drive takes"), str(raised.value)


def test_a_bad_motor_element_is_named_as_the_problem_file_names_it():
    with pytest.raises(ss.ProblemError) as raised:
        ss.simulate_many(mass=1.0, stiffness=2.0, damping_ratio=0.141, drive_velocity=0.1, mu=0.1,
                         static_ratio=1.5, drive_inertia=[0.5, -1.0], drive_kp=60.0, drive_ki=900.0)
    assert str(raised.value).startswith("simulate_many: element 1: drive.inertia = -1"), str(raised.value)


def test_a_rotary_file_loads_and_its_errors_name_the_rotary_keys_as_the_command_line_does(cli):
    drill = ROOT / "problems" / "drill-string.toml"
    run = cli("simulate", drill, "--format", "json")
    assert run.code == 0, run.stderr
    assert ss.simulate(ss.load(drill)) == run.json()
    for fields in [{"system.inertia": -1.0}, {"system.mass": 1.0}, {"system.drive_speed_rpm": -40.0}]:
        ((path, value),) = fields.items()
        run = cli("simulate", drill, "--set", f"{path}={value!r}")
        assert run.code == 2, run.stderr
        with pytest.raises(ss.ProblemError) as raised:
            ss.simulate(ss.load(drill, set=fields))
        assert str(raised.value) == run.python_message(), fields


def test_sweep_of_a_rotary_motor_file_is_the_command_lines_json(cli, tmp_path):
    # The drill string over both gains and the load's inertia: sliding designs (undetermined
    # period, null in the JSON) and stick-slip ones; the axes in the file's order as TOML
    # groups them (drive's keys, then system's), named in rotary units.
    swept = tmp_path / "drill-sweep.toml"
    swept.write_text((ROOT / "problems" / "drill-string.toml").read_text()
                     + "\n[sweep]\ndrive.kp = [1000.0, 38000.0]\nsystem.inertia = [2149.39, 3000.0]\n"
                     + "drive.ki = [100.0, 100000.0]\n")
    csv = cli("sweep", swept, "--format", "csv")
    assert csv.code == 0, csv.stderr
    json_run = cli("sweep", swept, "--format", "json")
    assert json_run.code == 0, json_run.stderr
    rows = json_run.json()
    got = ss.sweep(ss.load(swept))
    assert ",".join(got) == csv.stdout.splitlines()[0]
    assert list(got)[:3] == ["drive.kp", "drive.ki", "system.inertia"]
    assert list(got)[-4:] == DRIVE_METRICS
    assert len(rows) == 8 and all(list(row) == list(got) for row in rows)
    assert any(row["period"] is None for row in rows) and any(row["stick_slip"] for row in rows)
    for i, row in enumerate(rows):
        for name, expected in row.items():
            value = got[name][i].item()
            if expected is None:
                assert math.isnan(value), (i, name, value)
            else:
                # The JSON is exact (shortest round trip): the same bits, and the same kind
                # (a count an int, a flag a bool).
                assert (type(value), value) == (type(expected), expected), (i, name)
