"""Rooms of human size: no module of dfem over MAX_MODULE lines, no function over
MAX_FUNCTION lines (nested functions count in their parent), except the compiled kernels
listed below with the reason a split would cost.

Docstrings do not count: a numpydoc docstring documents every argument with its units,
so it grows with the interface, not with the code a reader must hold in their head."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "dfem"
MAX_MODULE = 600
MAX_FUNCTION = 80

#: compiled kernels allowed longer, with the reason: each is one loop over contacts, nodes
#: or bodies whose locals numba keeps in registers; split into calls it would pass a dozen
#: arrays per call per item (a call that inlining does not always remove in a prange body)
KERNELS = {
    "mechanics/kernels/contacts.py:contact_one_from":
        "the per-contact update: geometry, law and force of one contact in one pass",
    "mechanics/kernels/detection.py:detect":
        "the broad phase: one sweep over boundary nodes with its candidate table in locals",
}


def _docstring_lines(node) -> set[int]:
    """Line numbers of the docstrings of ``node`` and of everything in it."""
    lines = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            first = n.body[0] if n.body else None
            if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                    and isinstance(first.value.value, str)):
                lines.update(range(first.lineno, first.end_lineno + 1))
    return lines


def _length(node) -> int:
    """Lines of a function, its docstrings (and those nested in it) left out."""
    return node.end_lineno - node.lineno + 1 - len(_docstring_lines(node))


def _module_length(p: Path) -> int:
    text = p.read_text()
    return len(text.splitlines()) - len(_docstring_lines(ast.parse(text)))


def _functions():
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(PKG).as_posix()
        tree = ast.parse(p.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield f"{rel}:{node.name}", _length(node)


def test_no_module_over_the_limit():
    long = {p.relative_to(PKG).as_posix(): n for p in PKG.rglob("*.py")
            if (n := _module_length(p)) > MAX_MODULE}
    assert long == {}


def test_no_function_over_the_limit():
    long = {name: n for name, n in _functions() if n > MAX_FUNCTION and name not in KERNELS}
    assert long == {}, f"functions over {MAX_FUNCTION} lines: {long}"


def test_the_kernel_exceptions_exist_and_are_long():
    found = dict(_functions())
    for name in KERNELS:
        assert found.get(name, 0) > MAX_FUNCTION, name


def test_the_check_can_fail(tmp_path):
    """A planted 81-line function is seen (the ast measure counts its lines)."""
    src = "def f():\n" + "    x = 1\n" * 80
    node = ast.parse(src).body[0]
    assert _length(node) == 81 > MAX_FUNCTION
    # a docstring does not count, the code after it does
    doc = 'def f():\n    """Doc.\n\n    More.\n    """\n' + "    x = 1\n" * 80
    assert _length(ast.parse(doc).body[0]) == 81
