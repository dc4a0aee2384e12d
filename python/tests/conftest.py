"""Shared by the package's tests that run an inner pytest (pytester)."""

import os

import pytest

import lss_emu

PACKAGE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(lss_emu.__file__)))


@pytest.fixture
def inner_pytest_finds_lss_emu(monkeypatch):
    """The inner pytest runs in another directory: it imports lss_emu from where this one did."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(filter(None, [PACKAGE_ROOT, os.environ.get("PYTHONPATH")])))
