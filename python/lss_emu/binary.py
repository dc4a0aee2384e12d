"""Finding the lss-emu executable: $LSS_EMU, then PATH, then the build
directories of the repository (build/, build-release/) this package sits in or
the current directory is under."""

import os
import shutil

NAME = "lss-emu"
BUILD_DIRS = ("build", "build-release")


class BinaryNotFound(FileNotFoundError):
    """No lss-emu executable where the package looks; the message says where it looked."""


def _repo_roots():
    here = os.path.dirname(os.path.abspath(__file__))
    roots = [os.path.dirname(os.path.dirname(here))]  # <repo>/python/lss_emu -> <repo>
    d = os.getcwd()
    while True:
        roots.append(d)
        parent = os.path.dirname(d)
        if parent == d:
            return list(dict.fromkeys(roots))
        d = parent


def find_binary():
    """The path of lss-emu, or BinaryNotFound listing every place tried."""
    env = os.environ.get("LSS_EMU")
    if env:
        if os.path.isfile(env) and os.access(env, os.X_OK):
            return env
        raise BinaryNotFound("LSS_EMU=%s: no executable there" % env)
    on_path = shutil.which(NAME)
    if on_path:
        return on_path
    tried = []
    for root in _repo_roots():
        for d in BUILD_DIRS:
            p = os.path.join(root, d, NAME)
            if os.path.isfile(p) and os.access(p, os.X_OK):
                return p
            if os.path.isfile(os.path.join(root, "CMakeLists.txt")):
                tried.append(p)
    where = ("no %s" % " or ".join(tried)) if tried else \
        "no lss-emu source tree (with build/ or build-release/) above here"
    raise BinaryNotFound("%s not found: LSS_EMU is not set, PATH has no %s, %s; install the .deb "
                         "(or cmake --install build), or build it (cmake --build build --target lss-emu), "
                         "or set LSS_EMU=/path/to/lss-emu" % (NAME, NAME, where))
