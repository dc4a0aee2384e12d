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


# ---- the control API's shell blocks, run line by line against a daemon ------------------------

def control_blocks():
    """The ```sh blocks of the README's "Control API and fault injection" section, as lists of lines."""
    text = open(README, encoding="utf-8").read()
    section = text.split("\n## Control API and fault injection\n", 1)[1].split("\n## ", 1)[0]
    return [b.strip().splitlines() for b in re.findall(r"```sh\n(.*?)```", section, re.S)]


def comment_of(line):
    return line.split("  #", 1)[1].strip() if "  #" in line else ""


def sh(line, url, timeout=30):
    import subprocess
    from lss_emu import find_binary
    env = dict(os.environ, C=url, PATH=os.path.dirname(find_binary()) + os.pathsep + os.environ["PATH"])
    p = subprocess.run(["bash", "-c", line], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env,
                       timeout=timeout, text=True)
    return p.returncode, p.stdout


def test_the_readme_control_blocks_do_what_their_comments_say(lss_emu_factory):
    import json
    emu = lss_emu_factory(boot_delay=0.2)  # the README's daemon: six LSS-ST1, IDs 0-5
    emu.wait_booted()
    curl, faults, ctl = [b for b in control_blocks() if b[0].startswith(("C=", "curl", "export"))]
    assert curl[0] == "C=http://127.0.0.1:7070"  # the port of the section's own daemon; ours is free-picked
    for line in curl[1:]:
        status, out = sh(line.replace("timeout 5 ", "timeout 1 "), emu.control_url)
        if "/v1/sniff" in line:
            assert status == 124 and all(json.loads(l) for l in out.splitlines()), (line, out)
            continue
        if "/v1/events" in line:  # Server-Sent Events until the timeout: every data line is JSON
            data = [l[len("data: "):] for l in out.splitlines() if l.startswith("data: ")]
            assert status == 124 and "event: state" in out and all(json.loads(d) is not None for d in data), (line, out)
            continue
        assert status == 0 and '"error"' not in out, (line, out)
        if "/metrics" in line:
            assert out.strip() == comment_of(line), (line, out)  # the comment shows what it prints
    servo = emu.servo(3)
    assert servo["status"] == 10 and servo["safe_mode_reason"] == 2  # the brownout, latched
    assert emu.environment()["supply_mv"] == 11100  # and the supply back
    added = []
    for line in faults:
        status, out = sh(line, emu.control_url)
        assert status == 0 and '"error"' not in out, (line, out)
        if "-X POST" in line:
            added.append(json.loads(out)["id"])
        elif line.endswith("$C/v1/faults/f3                    # the third: corrupt_reply"):
            assert json.loads(out)["kind"] == "corrupt_reply"
    assert added == ["f%d" % i for i in range(1, 13)] and emu.faults() == []
    status, out = sh("set -e\n" + "\n".join(ctl), emu.control_url)  # one shell: the export holds
    assert status == 0, out
    assert emu.environment()["supply_mv"] == 5200 and emu.faults() == []  # ctl env, then ctl fault clear
