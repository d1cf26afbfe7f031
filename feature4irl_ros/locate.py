"""Where the project's files are: shipped experts and bags, ``.msg`` definitions, working folders.

Looked up through the installation, never relative to a module file, so the same code works from an
editable source checkout (``tools/setup.sh``), a pip install and a colcon install space:

1. an explicit path (a command-line option or node parameter) wins, then an environment variable
   (``$FEATURE4IRL_SHIPPED_DIR``, ``$FEATURE4IRL_MSG_DIR``), which reaches every worker process;
2. an editable install names its source checkout in its ``direct_url.json`` (PEP 610);
3. an install space holds the data files under ``share/feature4irl_ros/`` of its prefix
   (``$AMENT_PREFIX_PATH`` after ``source install/setup.bash``, or the interpreter's prefix).
"""

from __future__ import annotations

import functools
import json
import os
import sys
from importlib import metadata
from pathlib import Path
from urllib.parse import unquote, urlparse

from feature4irl_ros.errors import MissingFileError

PACKAGE = "feature4irl_ros"
MSG_PACKAGE = "feature4irl_msgs"
SHIPPED_DIR_VARIABLE = "FEATURE4IRL_SHIPPED_DIR"
SHIPPED_DIR_HELP = (f"the checkout's bags/ (or the install's share/feature4irl_ros/bags); {SHIPPED_DIR_VARIABLE}=DIR "
                    "reads the bags and experts from DIR instead (laid out like bags/). Cells store the bag's "
                    "checksums, so cells of another recording run again.")


@functools.cache
def source_checkout() -> Path | None:
    """The source tree of an editable install of this package, or None for a regular install."""
    try:
        text = metadata.distribution(PACKAGE).read_text("direct_url.json")
    except metadata.PackageNotFoundError:
        return None
    if not text:
        return None
    info = json.loads(text)
    url = urlparse(info.get("url", ""))
    if url.scheme != "file" or not info.get("dir_info", {}).get("editable"):
        return None
    root = Path(unquote(url.path))
    return root if (root / "package.xml").is_file() else None


def _share_dirs(package: str) -> list[Path]:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(prefix) / "share" / package for prefix in prefixes]


def _first(candidates: list[Path], marker: str, what: str, fix: str) -> Path:
    for candidate in candidates:
        if (candidate / marker).exists():
            return candidate
    searched = ", ".join(str(c) for c in candidates) or "nothing"
    raise MissingFileError(f"{what} not found (searched {searched}); {fix}")


def shipped_dir(explicit: Path | str | None = None) -> Path:
    """The folder with ``manifest.json``, ``<task>/`` bags and ``experts/<task>/`` policies
    (``$FEATURE4IRL_SHIPPED_DIR`` overrides the checkout's, e.g. to run the grid on other recordings)."""
    candidates = [Path(explicit)] if explicit else []
    chosen = os.environ.get(SHIPPED_DIR_VARIABLE)
    if chosen and not explicit:  # set on purpose: never fall back to the checkout's bags behind the user's back
        if not (Path(chosen) / "manifest.json").is_file():
            raise MissingFileError(f"${SHIPPED_DIR_VARIABLE}={chosen} holds no manifest.json: point it at a folder "
                                   "laid out like the checkout's bags/ (manifest.json, <task>/, experts/<task>/), "
                                   "or unset it")
        return Path(chosen)
    checkout = source_checkout()
    if checkout is not None:
        candidates.append(checkout / "bags")
    candidates += [share / "bags" for share in _share_dirs(PACKAGE)]
    return _first(candidates, "manifest.json", "shipped experts and bags",
                  f"pass the folder explicitly (--shipped-dir / shipped_dir:=... / ${SHIPPED_DIR_VARIABLE}), or run "
                  "tools/setup.sh in a checkout, or install the package (colcon build) so "
                  "share/feature4irl_ros/bags exists")


def expert_dir(env_id: str, explicit_root: Path | str | None = None) -> Path:
    """``<shipped>/experts/<env_id>`` (it may not exist: the id has no shipped expert)."""
    return shipped_dir(explicit_root) / "experts" / env_id


def shipped_bag(env_id: str, explicit_root: Path | str | None = None) -> Path:
    """``<shipped>/<env_id>``, the shipped demonstration bag of a task (it may not exist)."""
    return shipped_dir(explicit_root) / env_id


def msg_dir() -> Path:
    """The folder of ``feature4irl_msgs``' ``.msg`` files (``$FEATURE4IRL_MSG_DIR`` overrides)."""
    candidates: list[Path] = []
    if os.environ.get("FEATURE4IRL_MSG_DIR"):
        candidates.append(Path(os.environ["FEATURE4IRL_MSG_DIR"]))
    checkout = source_checkout()
    if checkout is not None:
        candidates.append(checkout / "msg_defs" / MSG_PACKAGE / "msg")
    candidates += [share / "msg" for share in _share_dirs(MSG_PACKAGE)]
    return _first(candidates, "EnvState.msg", "feature4irl_msgs .msg files",
                  "run tools/setup.sh, source the colcon install space, or set FEATURE4IRL_MSG_DIR "
                  "to msg_defs/feature4irl_msgs/msg")


def import_root() -> Path:
    """The folder the running ``feature4irl_ros`` package is imported from (put on a Ray worker's
    ``PYTHONPATH`` so it runs the same code as the driver, e.g. a git worktree's)."""
    import importlib.util

    spec = importlib.util.find_spec(PACKAGE)
    locations = list(spec.submodule_search_locations or []) if spec is not None else []
    return Path(locations[0]).resolve().parent if locations else work_dir()


def work_dir() -> Path:
    """Where scratch output goes by default: the checkout for an editable install, else the current folder."""
    checkout = source_checkout()
    return checkout if checkout is not None else Path.cwd()
