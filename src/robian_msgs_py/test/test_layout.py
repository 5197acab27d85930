"""The workspace layout: four ament_python packages that colcon and ros2 recognise."""

from __future__ import annotations

import configparser
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
PACKAGES = ("robian_msgs_py", "robian_sim", "robian_gse", "robian_control")


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_is_valid_format_3(pkg):
    from catkin_pkg.package import parse_package

    package = parse_package(str(REPO / "src" / pkg / "package.xml"))  # validates
    assert package.name == pkg
    assert package.package_format == 3
    assert [e.tagname for e in package.exports if e.tagname == "build_type"] == ["build_type"]
    build_type = next(e.content for e in package.exports if e.tagname == "build_type")
    assert build_type == "ament_python"
    assert package.licenses and package.maintainers


@pytest.mark.parametrize("pkg", PACKAGES)
def test_setup_cfg_resource_marker_and_setup_py(pkg):
    root = REPO / "src" / pkg
    cfg = configparser.ConfigParser()
    cfg.read(root / "setup.cfg")
    assert cfg["install"]["install_scripts"] == f"$base/lib/{pkg}"
    assert cfg["develop"]["script_dir"] == f"$base/lib/{pkg}"
    assert (root / "resource" / pkg).is_file()
    setup = (root / "setup.py").read_text()
    assert "share/ament_index/resource_index/packages" in setup
    assert (root / pkg / "__init__.py").is_file()


def test_colcon_list_shows_the_four_as_ament_python():
    colcon = REPO / ".venv" / "bin" / "colcon"
    if not colcon.exists():
        colcon = Path(shutil.which("colcon") or "colcon")
    result = subprocess.run(
        [str(colcon), "list"],
        cwd=REPO / "ros_ws",
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    rows = {}
    for line in result.stdout.splitlines():
        name, path, kind = line.split("\t")
        rows[name] = (path, kind)
    assert set(rows) == set(PACKAGES), result.stdout
    for pkg, (path, kind) in rows.items():
        assert kind == "(ros.ament_python)", line
        assert (REPO / "ros_ws" / path).resolve() == (REPO / "src" / pkg).resolve()


def test_installed_layout_has_index_and_share():
    """After make build: the ament index and share/<pkg>/package.xml, as ros2 expects."""
    install = REPO / "ros_ws" / "install"
    if not install.is_dir():
        pytest.fail("ros_ws/install is missing: run `make build`")
    for pkg in PACKAGES:
        prefix = install / pkg
        assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / pkg).exists()
        assert (prefix / "share" / pkg / "package.xml").is_file()
