"""Every data file of a package (templates, static files, designs, maps, schemas; not its
README) is named by the package data of ``pyproject.toml``, so an installed copy (``pip
install .``, as ``scripts/demo`` makes) holds what the source tree holds."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_every_data_file_of_a_package_is_installed():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["tool"]["setuptools"]
    patterns = config["package-data"]
    missing = []
    for package in ("agents", "replays", "study_server", "analysis", "quixote"):
        folder = ROOT / package
        data = {p for p in folder.rglob("*") if p.is_file() and p.suffix not in (".py", ".pyc", ".md")
                and "__pycache__" not in p.parts}
        named = {p for pattern in patterns.get(package, ()) for p in folder.glob(pattern)}
        missing += sorted(str(p.relative_to(ROOT)) for p in data - named)
    assert not missing, f"not in [tool.setuptools.package-data]: {missing}"
