"""simulate(): the same run as the binary, bit for bit — summary.json and timeseries.csv."""

import csv
import json
import math
import tomllib

import numpy as np
import pytest

import impmap

SCENARIO = "scenarios/paper-simulation.toml"


def comparable(summary):
    """The summary without what differs from run to run: the date and the wall times."""
    s = json.loads(json.dumps(summary))
    del s["provenance"]["date"]
    del s["timing"]
    return s


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {h: np.array([float(r[i]) if r[i] != "" else math.nan for r in body]) for i, h in enumerate(header)}
    return cols


@pytest.fixture(scope="module")
def binary_run(tmp_path_factory, root, run_bin):
    out = tmp_path_factory.mktemp("sim") / "out"
    p = run_bin("simulate", SCENARIO, "--out", str(out), cwd=root)
    assert p.returncode == 0, p.stderr
    return json.loads((out / "summary.json").read_text()), read_csv(out / "timeseries.csv")


@pytest.fixture(scope="module")
def py_run(root):
    import os

    cwd = os.getcwd()
    os.chdir(root)
    try:
        return impmap.simulate(SCENARIO)
    finally:
        os.chdir(cwd)


def test_summary_equals_summary_json_bit_for_bit(binary_run, py_run):
    want, _ = binary_run
    got = py_run.summary
    assert comparable(got) == comparable(want)
    # every float compared by its bits, not only by ==
    def floats(v, path=""):
        if isinstance(v, dict):
            for k, x in v.items():
                yield from floats(x, f"{path}.{k}")
        elif isinstance(v, list):
            for i, x in enumerate(v):
                yield from floats(x, f"{path}[{i}]")
        elif isinstance(v, float):
            yield path, v.hex()
    assert dict(floats(comparable(got))) == dict(floats(comparable(want)))
    assert got["provenance"]["command"] == "simulate"
    assert got["models"]["LDMM"]["max_error_norm"] < 1e-12
    assert got["models"]["SMM"]["max_error_norm"] > 1e-3
    assert set(got["timing"]) == {"integration_seconds", "total_seconds"}


def test_time_series_equal_timeseries_csv(binary_run, py_run):
    _, cols = binary_run
    r = py_run
    assert np.array_equal(r.t, cols["t"])
    assert np.array_equal(r.force[:, 0], cols["Fx"]) and np.array_equal(r.force[:, 1], cols["Fy"])
    assert np.array_equal(r.cic_x[:, 0], cols["cic_x"]) and np.array_equal(r.cic_x[:, 1], cols["cic_y"])
    assert list(r.models) == ["SMM", "CCT", "LDMM"]
    for label, m in r.models.items():
        p = label.lower() + "_"
        assert m.method == label.lower()
        k = len(m.t)
        assert np.array_equal(m.q[:, 1], cols[p + "q2"][:k])
        assert np.array_equal(m.qd[:, 0], cols[p + "qd1"][:k])
        assert np.array_equal(m.x[:, 1], cols[p + "y"][:k])
        assert np.array_equal(m.error[:, 0], cols[p + "ex"][:k])
        assert np.array_equal(m.singularity, cols[p + "sing"][:k])
        assert np.array_equal(m.mass[:, 0, 1], cols[p + "M12"][:k])
        assert np.array_equal(m.damping[:, 1, 0], cols[p + "D21"][:k])
        assert np.array_equal(m.stiffness[:, 1, 1], cols[p + "K22"][:k])
        assert m.failure is None
        assert m.mass.shape == (k, 2, 2) and m.q.flags["C_CONTIGUOUS"]


def test_canonical_is_what_impmap_paper_runs(tmp_path, run_bin):
    p = run_bin("paper", "--out", str(tmp_path / "paper"))
    assert p.returncode == 0, p.stderr
    want = json.loads((tmp_path / "paper" / "summary.json").read_text())
    got = impmap.simulate().summary
    assert got["provenance"]["command"] == "paper"
    assert comparable(got) == comparable(want)


def test_dict_scenario_runs_the_same_model(root, py_run):
    d = tomllib.loads((root / SCENARIO).read_text())
    d["simulation"]["end_time"] = 6.0  # shorter: the first force window only
    d["force"]["segments"] = d["force"]["segments"][:1]
    r = impmap.simulate(d)
    assert r.summary["provenance"]["input"]["file"] == "<dict>"
    assert tomllib.loads(r.scenario_toml)["simulation"]["end_time"] == 6.0
    k = len(r.t)
    assert r.t[-1] == 6.0
    for label, m in r.models.items():
        full = py_run.models[label]
        assert np.array_equal(m.q, full.q[:k]), label
        assert np.array_equal(m.stiffness, full.stiffness[:k]), label


def test_dict_scenario_errors_name_the_key(root):
    d = tomllib.loads((root / SCENARIO).read_text())
    d["simulation"]["solver"] = "ode9"
    with pytest.raises(impmap.ScenarioError, match="simulation.solver"):
        impmap.simulate(d)
    d = tomllib.loads((root / SCENARIO).read_text())
    d["gains"]["unknown_key"] = 1.0
    with pytest.raises(impmap.ScenarioError, match="unknown_key"):
        impmap.simulate(d)


def test_urdf_scenario_equals_the_binary(tmp_path, root, run_bin, monkeypatch):
    """A URDF scenario (the UR5's pose task, shortened to its first push) runs as the chain
    pipeline of `impmap simulate`: the same summary.json and timeseries.csv, bit for bit."""
    text = (root / "scenarios" / "ur5-pose.toml").read_text()
    short = text.replace("end_time = 10.0", "end_time = 3.0")
    assert short != text, "the UR5 scenario's end_time line changed; update this test"
    lines, kept, skip = short.splitlines(keepends=True), [], False
    # drop the second force segment (it starts after the shortened end)
    seen = 0
    for line in lines:
        if line.startswith("[[force.segments]]"):
            seen += 1
            skip = seen == 2
        elif line.startswith("[") and not line.startswith("[[force"):
            skip = False
        if not skip:
            kept.append(line)
    urdf = 'urdf = "../robots/ur5/ur5.urdf"'
    assert urdf in short, "the UR5 scenario's urdf line changed; update this test"
    f = tmp_path / "ur5-short.toml"
    f.write_text("".join(kept).replace(urdf, f'urdf = "{root / "robots" / "ur5" / "ur5.urdf"}"'))
    out = tmp_path / "ur5"
    p = run_bin("simulate", "ur5-short.toml", "--out", str(out), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    want = json.loads((out / "summary.json").read_text())
    monkeypatch.chdir(tmp_path)
    r = impmap.simulate("ur5-short.toml")
    assert comparable(r.summary) == comparable(want)
    assert r.summary["models"]["LDMM"]["max_error_norm"] < 1e-9
    cols = read_csv(out / "timeseries.csv")
    assert r.header == list(cols)
    coords = [h[len("cic_"):] for h in r.header if h.startswith("cic_")]
    assert coords == ["x", "y", "z", "rx", "ry", "rz"]
    for j, c in enumerate(coords):
        assert np.array_equal(r.cic_x[:, j], cols[f"cic_{c}"])
    for label, m in r.models.items():
        p_ = label.lower() + "_"
        for i in range(6):
            assert np.array_equal(m.q[:, i], cols[f"{p_}q{i + 1}"]), (label, i)
        for j, c in enumerate(coords):
            assert np.array_equal(m.x[:, j], cols[p_ + c]), (label, c)
            assert np.array_equal(m.error[:, j], cols[p_ + "e" + c]), (label, c)
        assert np.array_equal(m.stiffness[:, 5, 5], cols[p_ + "K66"])


def test_an_unstable_step_is_refused_as_the_cli_refuses_it(root, tmp_path, run_bin):
    d = tomllib.loads((root / SCENARIO).read_text())
    d["simulation"].update(solver="ode1", step=0.5, end_time=400.0, output_interval=0.5)
    with pytest.raises(impmap.ScenarioError, match="simulation.step") as e:
        impmap.simulate(d)
    with pytest.warns(impmap.ScenarioWarning):
        r = impmap.simulate(d, allow_unstable=True)
    assert r.summary["cic"]["failure"] is not None
    # the binary refuses the same scenario with the same message
    text = (root / SCENARIO).read_text()
    for key, value in (("solver", '"ode1"'), ("step", "0.5"), ("end_time", "400.0"), ("output_interval", "0.5")):
        lines = text.splitlines()
        i = next(k for k, line in enumerate(lines) if line.startswith(f"{key} ="))
        lines[i] = f"{key} = {value}"
        text = "\n".join(lines) + "\n"
    (tmp_path / "u.toml").write_text(text)
    p = run_bin("check", "u.toml", cwd=tmp_path)
    assert p.returncode != 0
    cli = p.stderr.strip().removeprefix("error: ")
    ours = str(e.value)
    # same message after the location (file:line differ: <dict> vs u.toml)
    assert cli.split(": ", 1)[1].split(": ", 1)[1] == ours.split(": ", 1)[1].split(": ", 1)[1], (cli, ours)


def test_canonical_scenario_text(root):
    assert impmap.canonical_scenario() == (root / SCENARIO).read_text()


def test_dataframe(py_run):
    import pandas as pd

    df = py_run.to_dataframe()
    assert isinstance(df, pd.DataFrame)
    assert len(df) == len(py_run.t)
    assert np.array_equal(df["ldmm_q1"].to_numpy(), py_run.models["LDMM"].q[:, 0])
    assert np.array_equal(df["cct_K12"].to_numpy(), py_run.models["CCT"].stiffness[:, 0, 1])
    assert list(df.columns) == py_run.header
