"""The ways to install lss-emu, as README.md and python/README.md give them, work on
Debian 12 without the network: pip into a virtual environment (Debian's setuptools, no
build isolation, no index), and the Debian package CPack builds (lss-emu_<version>_amd64.deb,
taken apart with dpkg-deb -x, never installed system-wide). Each brings the pytest plugin
along through its pytest11 entry point, and loading it both ways at once is harmless."""

import glob
import os
import re
import shutil
import subprocess
import sys

import pytest

import lss_emu

PACKAGE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(lss_emu.__file__)))
REPO = os.path.dirname(PACKAGE_ROOT)
PLUGIN = "lss_emu.pytest_plugin"
MARKER_LINE = "@pytest.mark.lss_emu(servos=None, **options)"


def run(*cmd, env=None, **kw):
    env = dict({k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LSS_EMU")}, **(env or {}))
    p = subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env,
                       timeout=300, **kw)
    assert p.returncode == 0, "%s -> %d:\n%s" % (" ".join(map(str, cmd)), p.returncode, p.stdout.decode())
    return p.stdout.decode()


def project_version():
    cmake = open(os.path.join(REPO, "CMakeLists.txt"), encoding="utf-8").read()
    return re.search(r"project\(lss-emu VERSION (\S+)", cmake).group(1)


def readme_block(path, marker):
    """The ```sh block of `path` that follows the line holding `marker`."""
    text = open(os.path.join(REPO, path), encoding="utf-8").read()
    return re.search(re.escape(marker) + r".*?```sh\n(.*?)```", text, re.S).group(1)


def test_pip_installs_it_into_a_venv_offline(tmp_path):
    """python/README.md's recipe, as written, from a copy of the tree (pip builds where it is given)."""
    recipe = readme_block("python/README.md", "<!-- install:venv -->").strip()
    assert recipe == ("/usr/bin/python3 -m venv --system-site-packages venv && "
                      "venv/bin/pip install --no-build-isolation --no-index ./python")
    shutil.copytree(PACKAGE_ROOT, tmp_path / "python", ignore=shutil.ignore_patterns("__pycache__", "build",
                                                                                      "*.egg-info"))
    run("sh", "-c", recipe + " --quiet", cwd=tmp_path)
    py = tmp_path / "venv" / "bin" / "python"
    out = run(py, "-c", "import lss_emu, importlib.metadata as m; print(lss_emu.__file__); "
                        "print([e.value for e in m.entry_points(group='pytest11') if e.name == %r]); "
                        "print(m.version('lss-emu'))" % PLUGIN, cwd=tmp_path)
    where, plugins, version = out.splitlines()[-3:]
    assert where.startswith(str(tmp_path / "venv")) and "site-packages" in where
    assert plugins == "['%s']" % PLUGIN
    assert version == project_version()  # pyproject.toml and project(VERSION) agree (CMake checks it too)
    markers = run(py, "-m", "pytest", "-p", "no:cacheprovider", "--markers", cwd=tmp_path)  # no -p: the entry point
    assert MARKER_LINE in markers
    both = run(py, "-m", "pytest", "-p", "no:cacheprovider", "-p", PLUGIN, "--markers", cwd=tmp_path)
    assert both.count(MARKER_LINE) == 1
    assert not glob.glob(os.path.join(PACKAGE_ROOT, "*.egg-info")), "the source tree got an egg-info"


def test_the_plugin_loads_once_from_an_egg_info_beside_the_source_and_with_p(tmp_path):
    """A source tree with an egg-info left in it (what pip's in-tree build leaves) and
    `-p lss_emu.pytest_plugin`, as the source-tree instructions say: one registration."""
    shutil.copytree(os.path.join(PACKAGE_ROOT, "lss_emu"), tmp_path / "lss_emu",
                    ignore=shutil.ignore_patterns("__pycache__"))
    info = tmp_path / "lss_emu.egg-info"
    info.mkdir()
    (info / "PKG-INFO").write_text("Metadata-Version: 2.1\nName: lss-emu\nVersion: %s\n" % project_version())
    pyproject = open(os.path.join(PACKAGE_ROOT, "pyproject.toml"), encoding="utf-8").read()
    entry = re.search(r"\[project\.entry-points\.pytest11\]\n\"?([^\"= ]+)\"? = \"([^\"]+)\"", pyproject)
    (info / "entry_points.txt").write_text("[pytest11]\n%s = %s\n" % entry.groups())
    (tmp_path / "test_one.py").write_text("def test_fixture_there(lss_emu_factory):\n    assert lss_emu_factory\n")
    env = {"PYTHONPATH": str(tmp_path), "PYTHONDONTWRITEBYTECODE": "1"}
    for args in (["-p", PLUGIN], []):
        out = run(sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args, "test_one.py",
                  env=env, cwd=tmp_path)
        assert "1 passed" in out, out


def build_dir():
    binary = os.environ.get("LSS_EMU")
    if not binary or not os.path.isfile(os.path.join(os.path.dirname(binary), "CPackConfig.cmake")):
        pytest.skip("LSS_EMU is not the lss-emu of a configured build directory (ctest sets it)")
    return os.path.dirname(binary)


def test_the_debian_package_holds_binary_models_package_and_plugin(tmp_path):
    """cpack builds lss-emu_<version>_amd64.deb; taken apart with dpkg-deb -x, its binary
    runs, its Python package imports from /usr/lib/python3/dist-packages and pytest finds
    the plugin there by its entry point."""
    build = build_dir()
    run("cpack", "-G", "DEB", "-B", tmp_path / "out", "--config", os.path.join(build, "CPackConfig.cmake"),
        cwd=build)
    version = project_version()
    deb = tmp_path / "out" / ("lss-emu_%s_amd64.deb" % version)
    assert deb.is_file(), os.listdir(tmp_path / "out")
    fields = run("dpkg-deb", "-f", deb, "Package", "Version", "Depends")
    assert "Package: lss-emu" in fields and "Version: %s" % version in fields
    depends = fields.split("Depends:", 1)[1]
    for dep in ("libmujoco", "python3-serial", "python3"):
        assert dep in depends, fields
    root = tmp_path / "root"
    run("dpkg-deb", "-x", deb, root)
    assert run(root / "usr/bin/lss-emu", "--version") == "lss-emu %s\n" % version
    assert (root / "usr/share/lss-emu/models/arm-4dof.xml").is_file()
    site = root / "usr/lib/python3/dist-packages"
    assert (site / "lss_emu" / "pytest_plugin.py").is_file()
    assert (site / ("lss_emu-%s.egg-info" % version) / "entry_points.txt").is_file()
    env = {"PYTHONPATH": str(site), "PATH": "%s:%s" % (root / "usr/bin", os.environ["PATH"]),
           "PYTHONDONTWRITEBYTECODE": "1"}
    out = run("/usr/bin/python3", "-c", "import lss_emu; print(lss_emu.__file__); print(lss_emu.find_binary())",
              env=env, cwd=tmp_path)
    assert out.splitlines() == [str(site / "lss_emu" / "__init__.py"), str(root / "usr/bin/lss-emu")]
    markers = run("/usr/bin/python3", "-m", "pytest", "-p", "no:cacheprovider", "--markers", env=env, cwd=tmp_path)
    assert MARKER_LINE in markers
    assert not list(site.rglob("__pycache__")), "bytecode shipped in the package"


def test_cmake_install_puts_it_where_debian_python_reads_it(tmp_path):
    """The README's `cmake --install build` (here into a DESTDIR): /usr/local's bin, share and
    Python directory of Debian's python3 (site.getsitepackages())."""
    build = build_dir()
    block = readme_block("README.md", "<!-- install:cmake -->")
    assert "sudo cmake --install build" in block
    run("cmake", "--install", build, env={"DESTDIR": str(tmp_path)})
    prefix = tmp_path / "usr/local"
    assert run(prefix / "bin/lss-emu", "--version") == "lss-emu %s\n" % project_version()
    assert (prefix / "share/lss-emu/models/single-servo-arm.xml").is_file()
    site = run("/usr/bin/python3", "-c", "import site; print([p for p in site.getsitepackages() "
                                         "if p.startswith('/usr/local/')][0])").strip()
    assert (tmp_path / site.lstrip("/") / "lss_emu" / "__init__.py").is_file(), site
