"""Importing a library with one optional dependency hidden."""

import importlib
import sys

import pytest

from agents.story_learning.hidden_imports import imported_without


@pytest.fixture
def packages(tmp_path, monkeypatch):
    """Two packages on the path: ``optional_dep``, and ``library``, which imports it only
    if it can (as thinc imports torch and scikit-learn pandas)."""
    (tmp_path / "optional_dep.py").write_text("VALUE = 1\n")
    (tmp_path / "library.py").write_text(
        "try:\n    import optional_dep\nexcept ImportError:\n    optional_dep = None\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield
    for name in ("optional_dep", "library"):
        sys.modules.pop(name, None)


def test_the_library_imports_without_it_and_it_imports_as_usual_afterwards(packages):
    with imported_without("optional_dep"):
        library = importlib.import_module("library")
        with pytest.raises(ImportError):
            importlib.import_module("optional_dep")
    assert library.optional_dep is None
    assert importlib.import_module("optional_dep").VALUE == 1
    assert "optional_dep" in sys.modules


def test_an_already_imported_package_is_not_hidden(packages):
    dep = importlib.import_module("optional_dep")
    with imported_without("optional_dep"):
        library = importlib.import_module("library")
    assert library.optional_dep is dep
    assert sys.modules["optional_dep"] is dep


def test_the_package_is_visible_again_after_an_error_in_the_block(packages):
    with pytest.raises(RuntimeError), imported_without("optional_dep"):
        raise RuntimeError("the library's import failed")
    assert importlib.import_module("optional_dep").VALUE == 1


def test_a_submodule_cannot_be_hidden():
    with pytest.raises(ValueError, match="not a top-level package"), \
            imported_without("sklearn.utils"):
        pass
