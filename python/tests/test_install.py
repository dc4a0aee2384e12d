"""`pip install ./python` into a virtual environment works without the network
(Debian's setuptools, no build isolation), and the installed package brings its
pytest plugin along through the pytest11 entry point."""

import os
import shutil
import subprocess
import sys

import lss_emu

PACKAGE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(lss_emu.__file__)))


def run(*cmd, **kw):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # only what the venv has
    p = subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env,
                       timeout=120, **kw)
    assert p.returncode == 0, "%s -> %d:\n%s" % (" ".join(map(str, cmd)), p.returncode, p.stdout.decode())
    return p.stdout.decode()


def test_pip_installs_it_into_a_venv(tmp_path):
    src = tmp_path / "python"  # a copy: pip builds in the tree it is given
    shutil.copytree(PACKAGE_ROOT, src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    venv = tmp_path / "venv"
    run(sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", venv)
    py = venv / "bin" / "python"
    run(py, "-m", "pip", "install", "--no-build-isolation", "--no-deps", "--no-index", "--quiet", src)
    out = run(py, "-c", "import lss_emu, importlib.metadata as m; print(lss_emu.__file__); "
                        "print([e.value for e in m.entry_points(group='pytest11') if e.name == 'lss_emu'])",
              cwd=tmp_path)
    where, plugins = out.splitlines()[-2:]
    assert where.startswith(str(venv)) and "site-packages" in where
    assert plugins == "['lss_emu.pytest_plugin']"
    markers = run(py, "-m", "pytest", "-p", "no:cacheprovider", "--markers", cwd=tmp_path)  # no -p: the entry point
    assert "@pytest.mark.lss_emu(servos=None, **options)" in markers
