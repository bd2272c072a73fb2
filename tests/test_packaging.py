"""The install lists every package of the source tree: an installed (not editable) ftcas has all of it."""
import tomllib

from helpers import ROOT


def test_every_source_package_is_installed():
    """pyproject.toml names its packages one by one (the top-level generators/ and codegen/ folders install
    under ftcas.*): every folder of Python sources under ftcas/ must be among them, and the C runtime's
    folders with their sources as package data; a wheel built without one missed ftcas.ocp, ftcas.vehicle
    and ftcas.fit."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages = set(config["packages"])
    found = {".".join(("ftcas",) + d.relative_to(ROOT / "ftcas").parts).rstrip(".")
             for d in [ROOT / "ftcas", *(p for p in (ROOT / "ftcas").rglob("*") if p.is_dir())]
             if any(d.glob("*.py")) and "__pycache__" not in d.parts}
    assert found - packages == set(), f"packages missing from pyproject.toml: {sorted(found - packages)}"
    codegen = ROOT / config["package-dir"]["ftcas.codegen"]
    for name, folder in (("ftcas.codegen", codegen), ("ftcas.codegen.fmi", codegen / "fmi")):
        assert name in packages and name in config["package-data"]
        assert any(folder.glob("*.h")), folder
