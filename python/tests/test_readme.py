"""The README's "Use it from pytest" test runs as written: it is taken out of
README.md and run by pytest with the plugin, so the README cannot rot."""

import os
import re

import lss_emu

pytest_plugins = ["pytester"]
PACKAGE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(lss_emu.__file__)))
README = os.path.join(PACKAGE_ROOT, "..", "README.md")


def readme_test():
    text = open(README, encoding="utf-8").read()
    section = text.split("\n## Use it from pytest\n", 1)[1].split("\n## ", 1)[0]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_pytest_example_passes(pytester, inner_pytest_finds_lss_emu):
    code = readme_test()
    assert 8 <= len(code.strip().splitlines()) <= 14  # "a complete test of about ten lines"
    pytester.makepyfile(test_readme_example=code)
    result = pytester.runpytest_subprocess("-p", "lss_emu.pytest_plugin", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=1)
