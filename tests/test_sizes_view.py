"""The type checker's static view of the law record ``Sizes`` (control/contract.py, under
``TYPE_CHECKING``) names the fields, in their order and as integers, of the ``Sizes`` built at
import from hsavctl/declarations.py."""

import ast
import inspect

from hsavctl.control import contract as records


def _static_view() -> list[tuple[str, str]]:
    tree = ast.parse(inspect.getsource(records))
    (view,) = [node for node in ast.walk(tree) if isinstance(node, ast.ClassDef) and node.name == "Sizes"]
    return [(s.target.id, ast.unparse(s.annotation)) for s in view.body
            if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name)]


def test_static_view_of_sizes_matches_the_built_record():
    assert _static_view() == [(f, "int") for f in records.Sizes._fields]
    assert all(t is int for t in records.Sizes.__annotations__.values())
