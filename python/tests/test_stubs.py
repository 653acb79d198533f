"""The type stubs (ardet/_ardet.pyi) describe the extension exactly: every public name, and
every function's and method's parameters in order, as the compiled module reports them."""

import ast
import pathlib

import ardet
from ardet import _ardet

STUB = pathlib.Path(__file__).resolve().parents[1] / "ardet" / "_ardet.pyi"


def stub_tree():
    return ast.parse(STUB.read_text())


def params(fn: ast.FunctionDef):
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n not in ("self",)]


def runtime_params(obj):
    """Parameter names from PyO3's `__text_signature__`, e.g. `($self, frame, detections=None)`."""
    sig = getattr(obj, "__text_signature__", None)
    assert sig, f"{obj!r} has no signature"
    names = [p.strip().split("=")[0] for p in sig.strip("()").split(",")]
    return [n for n in names if n not in ("", "*", "/", "$self")]


def test_every_public_name_has_a_stub():
    tree = stub_tree()
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    stubbed |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    public = {n for n in dir(_ardet) if not n.startswith("_")} | {"__version__"}
    assert public - stubbed - {"__version__"} == set()
    assert set(ardet.__all__) == public


def test_signatures_match_the_extension():
    checked = 0
    for node in stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            assert params(node) == runtime_params(getattr(_ardet, node.name)), node.name
            checked += 1
        if isinstance(node, ast.ClassDef) and node.name not in ("ArdetError", "InputError"):
            cls = getattr(_ardet, node.name)
            for item in node.body:
                if not isinstance(item, ast.FunctionDef):
                    continue
                is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list)
                if is_property or item.name.startswith("__") and item.name != "__init__":
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"
                    continue
                target = cls if item.name == "__init__" else getattr(cls, item.name)
                assert params(item) == runtime_params(target), f"{node.name}.{item.name}"
                checked += 1
    assert checked > 25
