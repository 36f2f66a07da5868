"""The Python examples run, with and without their optional dependencies."""

import importlib.util
import os
import subprocess
import sys



def run(root, name, *args, env=None):
    return subprocess.run(
        [sys.executable, str(root / "examples" / "python" / name), *args],
        capture_output=True, text=True, check=False, env=env,
    )


def test_figure6_example(root, tmp_path):
    out = tmp_path / "fig6.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = run(root, "figure6_paths.py", "--out", str(out), env=env)
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 10_000


def test_figure6_example_without_matplotlib_explains(root, tmp_path):
    # matplotlib is installed for the suite; the example is run with its import blocked.
    script = root / "examples" / "python" / "figure6_paths.py"
    code = (
        "import runpy, sys; sys.modules['matplotlib'] = None; "
        f"sys.argv = [{str(script)!r}, '--out', {str(tmp_path / 'f.png')!r}]; "
        f"runpy.run_path({str(script)!r}, run_name='__main__')"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stderr
    assert "matplotlib" in p.stdout
    assert not (tmp_path / "f.png").exists()


def test_ur5_example(root):
    p = run(root, "ur5_mapping.py")
    assert p.returncode == 0, p.stderr
    if importlib.util.find_spec("pinocchio") is None:
        assert "Pinocchio is not installed" in p.stdout
    else:
        assert "max |J_impmap - J_pinocchio|" in p.stdout


def test_docs_python_example_runs(root):
    text = (root / "docs" / "python.md").read_text()
    block = text.split("```python\n", 1)[1].split("```", 1)[0]
    p = subprocess.run([sys.executable, "-c", block], cwd=root, capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stderr
    assert float(p.stdout.strip()) < 1e-12  # LDMM's error against CIC
