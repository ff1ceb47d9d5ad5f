"""Every public name of ``import dfem`` has a numpydoc docstring that the reference shows.

A name that takes arguments documents each of them in a Parameters section; a function
that returns something has a Returns section; a lab-test module documents its ``build``.
"""

from __future__ import annotations

import inspect
import warnings

import pytest

import dfem

NAMES = [n for n in dfem.__all__ if n != "__version__"]


def _parse(obj):
    from numpydoc.docscrape import NumpyDocString

    text = inspect.getdoc(obj) or ""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpydoc's "wrong underline length" and the like
        return text, NumpyDocString(text)


def _documented(doc, section: str) -> set[str]:
    names = set()
    for p in doc[section]:
        for n in p.name.split(","):
            names.add(n.strip().lstrip("*"))
    return names


def _arguments(obj) -> list[str]:
    sig = inspect.signature(obj)
    return [p.name for p in sig.parameters.values()
            if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def _check_callable(name, obj, *, owner=None):
    text, doc = _parse(obj)
    assert text.strip(), f"dfem.{name} has no docstring"
    args = _arguments(obj)
    if args:
        documented = _documented(doc, "Parameters")
        if inspect.isclass(obj):
            documented |= _documented(doc, "Attributes")  # a dataclass's fields
        missing = [a for a in args if a not in documented]
        assert not missing, f"dfem.{name}: arguments without a Parameters entry: {missing}"
    if inspect.isfunction(obj):
        ret = inspect.signature(obj).return_annotation
        if ret not in (None, "None"):
            assert doc["Returns"] or doc["Yields"], f"dfem.{name} has no Returns section"


@pytest.mark.parametrize("name", NAMES)
def test_public_name_has_a_numpydoc_docstring(name):
    obj = getattr(dfem, name)
    if inspect.ismodule(obj):
        text, _ = _parse(obj)
        assert text.strip(), f"dfem.{name} has no module docstring"
        _check_callable(f"{name}.build", obj.build)
    else:
        _check_callable(name, obj)
