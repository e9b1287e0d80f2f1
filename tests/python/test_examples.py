"""The README's Python example runs as written, examples/fig_d_phantom.py makes its figure, and
`cmake --install` puts the package where Debian's /usr/bin/python3 finds it."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

from conftest import run

SOURCE = pathlib.Path(os.environ.get("FRDAC_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


def child_env(**extra):
    env = dict(os.environ, MPLBACKEND="Agg")
    env.update(extra)
    return env


def readme_python_example():
    text = (SOURCE / "README.md").read_text()
    section = text.split("\n## Python", 1)
    assert len(section) == 2, "README.md has no '## Python' section"
    blocks = re.findall(r"```python\n(.*?)```", section[1], flags=re.S)
    assert blocks, "README.md's Python section has no ```python block"
    return blocks[0]


def test_the_readme_example_runs_as_written(tmp_path):
    p = run([sys.executable, "-c", readme_python_example()], cwd=tmp_path, env=child_env())
    assert re.search(r"clearance [0-9.]+-[0-9.]+ mm", p.stdout), p.stdout
    assert (tmp_path / "clearance.png").stat().st_size > 1000


def test_the_paper_figure_example_runs_a_study_and_plots_it(tmp_path):
    out = tmp_path / "d_phantom.png"
    p = run([sys.executable, str(SOURCE / "examples" / "fig_d_phantom.py"), "--runs", "2", "--timeout", "2",
             "--work", str(tmp_path / "study"), "--out", str(out)], env=child_env())
    for level in ("static", "dynamic-slow", "dynamic-fast", "dynamic-mixed"):
        assert re.search(rf"^{level}: ours [0-9.]+ mm, Rydén [0-9.]+ mm, Welch p = ", p.stdout, flags=re.M), p.stdout
    assert out.stat().st_size > 1000
    assert (tmp_path / "study" / "summary.json").exists()


def test_cmake_install_puts_the_package_on_debians_python_path(tmp_path):
    cmake, build = os.environ.get("FRDAC_CMAKE"), os.environ.get("FRDAC_BUILD_DIR")
    if not cmake or not build:
        pytest.skip("FRDAC_CMAKE / FRDAC_BUILD_DIR are not set")
    stage = tmp_path / "stage"
    run([cmake, "--install", build, "--prefix", "/usr/local"], env=child_env(DESTDIR=str(stage)))
    found = list(stage.glob("usr/local/lib/python3*/dist-packages/frdac/_core*.so"))
    assert len(found) == 1, found
    site = found[0].parent.parent
    # Debian's python3, without PYTHONPATH, searches exactly that directory under /usr/local.
    clean = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    paths = subprocess.run(["/usr/bin/python3", "-c", "import sys; print('\\n'.join(sys.path))"],
                           capture_output=True, text=True, env=clean, check=True).stdout.split()
    assert "/" + str(site.relative_to(stage)) in paths, paths
    for f in ("__init__.py", "proximity.py", "proximity.pyi", "py.typed"):
        assert (site / "frdac" / f).exists(), f
    p = run(["/usr/bin/python3", "-c", "import frdac; V, F = frdac.phantom.generate(triangles=2000); "
             "print(frdac.__file__, len(F))"], env=dict(clean, PYTHONPATH=str(site)), cwd=tmp_path)
    assert str(site) in p.stdout and p.stdout.strip().endswith(" 2000")
