"""The README's Dask recipe, run as written on a LocalCluster of two worker
processes: its result equals the in-process call."""

import re

import numpy as np
import pytest

import stickslip as ss
from conftest import ROOT

distributed = pytest.importorskip("dask.distributed")


def recipe():
    text = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- dask recipe -->\s*```python\n(.*?)```", text, re.S)
    assert match, "README.md has no block marked <!-- dask recipe -->"
    return match.group(1)


def test_the_readme_recipe_on_a_local_cluster():
    code = recipe()
    assert "Client(SCHEDULER)" in code
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        namespace = {"SCHEDULER": cluster.scheduler_address}
        exec(compile(code, "README.md (dask recipe)", "exec"), namespace)
        workers = namespace["client"].scheduler_info()["workers"]
        assert len(workers) == 2
        namespace["client"].close()
    result, designs = namespace["result"], namespace["designs"]
    expected = ss.simulate_many(**designs)
    assert set(result) == set(expected)
    for name in expected:
        np.testing.assert_array_equal(result[name], expected[name], err_msg=name)
    assert result["period"].shape == expected["period"].shape and result["period"].size >= 10**5


def test_the_readme_notebook_example(tmp_path, monkeypatch):
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    text = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- notebook example -->\s*```python\n(.*?)```", text, re.S)
    assert match, "README.md has no block marked <!-- notebook example -->"
    monkeypatch.chdir(ROOT)
    code = match.group(1).replace('"sticking-time.svg"', repr(str(tmp_path / "sticking-time.svg")))
    namespace = {}
    exec(compile(code, "README.md (notebook example)", "exec"), namespace)
    assert (tmp_path / "sticking-time.svg").stat().st_size > 1000
    r, least = namespace["r"], namespace["least"]
    # The sticking time vanishes just above the least damping, not below it.
    zeta = namespace["zeta"]
    assert (r["sticking_time"][zeta > least + 1e-3] == 0).all()
    assert (r["sticking_time"][zeta < least - 1e-3] > 2.45).all()
