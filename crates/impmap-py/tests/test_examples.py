"""The other examples run when their optional dependencies are installed."""

import importlib.util
import os
import subprocess
import sys

import pytest


def run(root, name, *args, env=None):
    return subprocess.run(
        [sys.executable, str(root / "examples" / "python" / name), *args],
        capture_output=True, text=True, check=False, env=env,
    )


def test_figure6_example(root, tmp_path):
    if importlib.util.find_spec("matplotlib") is None:
        pytest.skip("matplotlib is not installed")
    out = tmp_path / "fig6.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = run(root, "figure6_paths.py", "--out", str(out), env=env)
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 10_000


def test_figure6_example_without_matplotlib_explains(root, tmp_path):
    if importlib.util.find_spec("matplotlib") is not None:
        pytest.skip("matplotlib is installed")
    p = run(root, "figure6_paths.py", "--out", str(tmp_path / "f.png"))
    assert p.returncode == 0 and "matplotlib" in p.stdout


def test_ur5_example(root):
    p = run(root, "ur5_mapping.py")
    assert p.returncode == 0, p.stderr
    if importlib.util.find_spec("pinocchio") is None:
        assert "Pinocchio is not installed" in p.stdout
    else:
        assert "max |J_impmap - J_pinocchio|" in p.stdout


def test_readme_python_example_runs(root):
    text = (root / "README.md").read_text()
    block = text.split("\n## Python\n", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    p = subprocess.run([sys.executable, "-c", block], cwd=root, capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stderr
    assert float(p.stdout.strip()) < 1e-12  # LDMM's error against CIC
