"""The version lives in VERSION; the core, the package metadata and the add-on's bl_info agree with it."""

import importlib.util
import tomllib
from pathlib import Path

import flowmotion

REPOSITORY = Path(__file__).resolve().parents[2]
VERSION = (REPOSITORY / "VERSION").read_text(encoding="utf-8").strip()


def test_version_file_holds_major_minor_patch():
    assert [part.isdigit() for part in VERSION.split(".")] == [True, True, True], VERSION


def test_package_reports_the_version_the_core_was_built_with():
    assert flowmotion.__version__ == VERSION


def test_pyproject_reads_the_version_file():
    with open(REPOSITORY / "pyproject.toml", "rb") as handle:
        pyproject = tomllib.load(handle)
    assert "version" not in pyproject["project"]
    assert "version" in pyproject["project"]["dynamic"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"file": "VERSION"}


def test_addon_bl_info_restates_the_version():
    spec = importlib.util.spec_from_file_location("flowmotion_build_zip", REPOSITORY / "addon" / "build_zip.py")
    build_zip = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build_zip)
    assert build_zip.addon_version() == VERSION  # bl_info["version"], parsed as Blender parses it
