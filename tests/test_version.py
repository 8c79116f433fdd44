"""One version: Cargo.toml's [workspace.package] spells it, the wheel and the extension take it
from there, and rust/ffi (its own workspace, so it cannot inherit it) repeats it, checked here."""

import re
import sys
from pathlib import Path

import offshore_crane as oc

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def workspace_version() -> str:
    version: str = tomllib.loads((ROOT / "Cargo.toml").read_text(encoding="utf-8"))["workspace"]["package"][
        "version"
    ]
    return version


def test_the_c_interface_states_the_workspace_version():
    ffi = tomllib.loads((ROOT / "rust" / "ffi" / "Cargo.toml").read_text(encoding="utf-8"))["package"]
    assert ffi["version"] == workspace_version()


def test_the_crates_in_the_workspace_inherit_it():
    for crate in ("core", "bindings"):
        package = tomllib.loads((ROOT / "rust" / crate / "Cargo.toml").read_text(encoding="utf-8"))["package"]
        assert package["version"] == {"workspace": True}, crate


def test_the_package_reports_it():
    assert oc.__version__ == workspace_version()


def test_the_changelog_has_an_entry_for_it():
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert re.search(rf"^## \[{re.escape(workspace_version())}\]", changelog, re.MULTILINE)
    assert re.search(r"^## \[Unreleased\]", changelog, re.MULTILINE)


def test_the_pkg_config_file_states_it():
    pc = (ROOT / "rust" / "ffi" / "offshore-crane.pc").read_text(encoding="utf-8")
    assert re.search(rf"^Version: {re.escape(workspace_version())}$", pc, re.MULTILINE)
