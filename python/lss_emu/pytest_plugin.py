"""pytest plugin of lss_emu (entry point pytest11; from a source tree:
``-p lss_emu.pytest_plugin``).

Fixtures:
- ``lss_emu``: one started Emulator per test, its options from the closest
  ``@pytest.mark.lss_emu(servos="1-3", boot_delay=0.3, ...)`` (module, class and
  function marks merge, the closest wins);
- ``lss_emu_factory``: ``lss_emu_factory(servos="1", ...)`` starts another one.

Each daemon lives in the test's tmp_path; at teardown it is stopped (SIGTERM, exit 0
checked: a bad exit is a test error). A failing test shows each daemon's log.
Option ``--lss-emu PATH`` names the executable (default: $LSS_EMU, PATH, build dirs).
"""

import pytest

from .emulator import Emulator

MARKER = "lss_emu"


def pytest_addoption(parser):
    parser.getgroup("lss-emu").addoption(
        "--lss-emu", dest="lss_emu_binary", default=None, metavar="PATH",
        help="the lss-emu executable (default: $LSS_EMU, then PATH, then the repository's build dirs)")


def pytest_configure(config):
    config.addinivalue_line("markers", "lss_emu(servos=None, **options): Emulator options of the lss_emu fixture")


class EmulatorFactory:
    """Starts emulators for one test and stops them all at its end."""

    def __init__(self, request, tmp_path):
        self._tmp_path = tmp_path
        self._binary = request.config.getoption("lss_emu_binary")
        self._node = request.node
        self.started = []

    def __call__(self, *args, **options):
        """Emulator(*args, **options), started, in a directory of the test's tmp_path."""
        options.setdefault("workdir", str(self._tmp_path / ("lss-emu-%d" % len(self.started))))
        if self._binary:
            options.setdefault("binary", self._binary)
        emu = Emulator(*args, **options)
        self.started.append(emu)
        self._node.stash.setdefault(_started_key, []).append(emu)
        return emu.start()

    def stop_all(self):
        errors = []
        for emu in reversed(self.started):
            try:
                emu.stop()
            except Exception as e:  # every daemon is stopped even when one fails
                errors.append(e)
        if errors:
            raise errors[0]


_started_key = pytest.StashKey()


@pytest.fixture
def lss_emu_factory(request, tmp_path):
    """A function starting Emulators (keywords: Emulator's); all are stopped after the test."""
    factory = EmulatorFactory(request, tmp_path)
    yield factory
    factory.stop_all()


@pytest.fixture
def lss_emu(request, lss_emu_factory):
    """One started Emulator, options from the test's ``@pytest.mark.lss_emu(...)`` marks."""
    args, options = (), {}
    for mark in reversed(list(request.node.iter_markers(MARKER))):  # farthest first: the closest wins
        args = mark.args or args
        options.update(mark.kwargs)
    return lss_emu_factory(*args, **options)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.failed:
        for emu in item.stash.get(_started_key, []):
            emu.mark_failed()
            report.sections.append(("lss-emu log (%s)" % emu.log_path, emu.log_tail(60)))
