"""Packaging: one version source, a complete package list, and a wheel that serves from anywhere."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import time
import tomllib
import urllib.request
import venv
from pathlib import Path

import pytest

from app import __version__
from app.resources import resource_dir
from app.web.app import create_app

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_version_when_installed_then_from_pyproject_everywhere() -> None:
    version = PYPROJECT["project"]["version"]
    assert __version__ == version
    assert create_app().version == version
    result = subprocess.run(
        [sys.executable, "-m", "app.cli", "--version"],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert result.stdout.strip() == f"dbn {version}"


def test_package_list_when_app_has_subpackages_then_every_one_is_listed() -> None:
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    on_disk = {
        ".".join(path.parent.relative_to(ROOT).parts)
        for path in (ROOT / "app").rglob("__init__.py")
    }
    assert on_disk <= listed, f"add to pyproject [tool.setuptools] packages: {on_disk - listed}"
    mapped = PYPROJECT["tool"]["setuptools"]["package-dir"]
    assert {mapped[f"app.{name}"] for name in ("static", "templates", "migrations")} == {
        "static",
        "templates",
        "migrations",
    }


def test_resource_dir_when_source_tree_then_top_level_folders() -> None:
    assert resource_dir("static") == ROOT / "static"
    assert (resource_dir("templates") / "base.html").is_file()
    assert (resource_dir("migrations") / "env.py").is_file()


def _copy_source(target: Path) -> Path:
    """The repository without its venv, caches and build output (pip builds in place)."""
    ignore = shutil.ignore_patterns(
        ".git", ".venv", "artifacts", "build", "dist", "*.egg-info", "__pycache__", ".*_cache"
    )
    shutil.copytree(ROOT, target, ignore=ignore)
    return target


def _get(url: str) -> tuple[int, str]:
    with urllib.request.urlopen(url, timeout=10) as response:  # noqa: S310 (127.0.0.1 only)
        return response.status, response.read().decode()


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_wheel_when_installed_in_fresh_venv_then_serves_gui_and_migrates_from_empty_folder(
    tmp_path: Path,
) -> None:
    source = _copy_source(tmp_path / "src")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    dist = tmp_path / "dist"
    subprocess.run(
        [python, "-m", "pip", "wheel", "-q", "--no-deps", "-w", dist, source],
        check=True,
        timeout=300,
    )
    (wheel,) = dist.glob("dbn-*.whl")
    subprocess.run([python, "-m", "pip", "install", "-q", wheel], check=True, timeout=300)
    shutil.rmtree(source)  # nothing of the checkout is left to fall back on

    empty = tmp_path / "empty"
    empty.mkdir()
    version = subprocess.run(
        [env_dir / "bin" / "dbn", "--version"], capture_output=True, text=True, check=True
    )
    assert version.stdout.strip() == f"dbn {PYPROJECT['project']['version']}"
    server = subprocess.Popen(
        [env_dir / "bin" / "dbn", "serve", "--port", "0", "--db", str(empty / "store.db")],
        cwd=empty,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert server.stdout is not None
        line = server.stdout.readline()
        match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert match, line
        base = f"http://127.0.0.1:{match.group(1)}"
        deadline = time.monotonic() + 60
        while True:
            try:
                status, _ = _get(f"{base}/healthz")
                if status == 200:
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        status, page = _get(f"{base}/")
        assert status == 200 and "/static/js/" in page
        status, script = _get(f"{base}/static/js/live.js")
        assert status == 200 and "EventSource" in script
        status, goals = _get(f"{base}/api/goals")
        assert status == 200 and isinstance(json.loads(goals), list)
        status, schema = _get(f"{base}/openapi.json")
        assert json.loads(schema)["info"]["version"] == PYPROJECT["project"]["version"]
        installed = subprocess.run(
            [python, "-c", "import app.resources as r; print(r.resource_dir('migrations'))"],
            capture_output=True,
            text=True,
            check=True,
            cwd=empty,
        )
        assert str(env_dir) in installed.stdout  # the packaged copy, not a checkout
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
        if server.stdout is not None:
            server.stdout.close()
