"""The wheel carries every package folder, and the console script is declared."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_ROOTS = {"envs": "envs", "estimators": "estimators", "baselines": "baselines",
                 "agents": "agents"}


def _package_folders() -> set[str]:
    """Every folder under the mapped roots that holds Python modules, as mavsoccer/... paths."""
    folders = set()
    for name, folder in PACKAGE_ROOTS.items():
        for module in (ROOT / folder).rglob("*.py"):
            if "__pycache__" in module.parts:
                continue
            relative = module.parent.relative_to(ROOT / folder)
            folders.add("/".join(["mavsoccer", name, *relative.parts]))
    return folders


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> zipfile.ZipFile:
    # Build from a copy: setuptools writes build/ and *.egg-info next to the sources.
    out = tmp_path_factory.mktemp("wheel")
    source = tmp_path_factory.mktemp("source") / "mavsoccer"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "build")
    source.mkdir()
    for folder in PACKAGE_ROOTS.values():
        shutil.copytree(ROOT / folder, source / folder, ignore=ignore)
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--quiet",
         "--disable-pip-version-check", str(source), "-w", str(out)],
        check=True, cwd=source, capture_output=True,
    )
    wheels = list(out.glob("mavsoccer-*.whl"))
    assert len(wheels) == 1
    return zipfile.ZipFile(wheels[0])


def test_every_package_folder_is_in_the_wheel(wheel):
    names = wheel.namelist()
    in_wheel = {name.rsplit("/", 1)[0] for name in names if name.endswith(".py")}
    missing = sorted(_package_folders() - in_wheel)
    assert not missing, f"package folders missing from the wheel: {missing}"


def test_wheel_ships_configs_zoo_and_the_console_script(wheel):
    names = wheel.namelist()
    configs = sorted((ROOT / "agents" / "configs").glob("*.yaml"))
    for config in configs:
        assert f"mavsoccer/agents/configs/{config.name}" in names
    # The shipped checkpoints travel with the package: the leaderboard needs no training.
    # Every file of every entry (an imitated entry has no RL Zoo3 config.yaml: tests/agents/
    # test_zoo.py says which files each kind of entry must have).
    for model in sorted((ROOT / "agents" / "zoo").glob("*/model.zip")):
        files = {f.name for f in model.parent.iterdir() if f.is_file()}
        assert {"model.zip", "meta.json"} <= files
        for file in sorted(files):
            assert f"mavsoccer/agents/zoo/{model.parent.name}/{file}" in names
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = wheel.read(entry_points).decode()
    assert "mavsoccer = mavsoccer.agents.cli:main" in text
