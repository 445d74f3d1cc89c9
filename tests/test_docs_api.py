"""The DuckDB query of docs/api.md runs over a sweep's runs and gives what numpy gives."""

from __future__ import annotations

import re

import numpy as np
import pytest

import hsavctl
from conftest import REPO


def test_the_duckdb_query_in_docs_api_md(tmp_path, monkeypatch):
    duckdb = pytest.importorskip("duckdb")
    text = (REPO / "docs/api.md").read_text()
    (query,) = re.findall(r"```sql\n(.*?)```", text, flags=re.S)
    sweep_text = (REPO / "scenarios/sweeps/ci-smoke.yaml").read_text()
    sweep_text = sweep_text.replace("base: ../fig1-altitude-step.yaml", f"base: {REPO / 'scenarios/fig1-altitude-step.yaml'}")
    sweep_text = sweep_text.replace("samples: 8", "samples: 3").replace("duration_s=15", "duration_s=3")
    (tmp_path / "ci-smoke.yaml").write_text(sweep_text)
    monkeypatch.chdir(tmp_path)
    sweep = hsavctl.run_sweep("ci-smoke.yaml", "results", workers=2)
    rows = duckdb.sql(query).fetchall()
    assert len(rows) == 3
    expected = {}
    for row in sweep.summary.to_pylist():
        run = sweep.run(row["run_id"])
        expected[row["run_id"]] = (row["uncertainty.mass"], row["uncertainty.c_l"],
                                   float(np.max(np.abs(run.columns["altitude_ft"] - run.columns["altitude_ref_ft"]))))
    assert {r[0] for r in rows} == set(expected)
    for run_id, mass, lift, error in rows:
        assert (mass, lift) == expected[run_id][:2]
        assert error == pytest.approx(expected[run_id][2], rel=1e-12)
    errors = [r[3] for r in rows]
    assert errors == sorted(errors, reverse=True)


def _exported_names_in_docs() -> list[str]:
    text = (REPO / "docs/api.md").read_text()
    section = text.split("## Exported names", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^- `([A-Za-z_][A-Za-z0-9_]*)`$", section, flags=re.M)


def test_the_exported_names_in_docs_api_md_are_hsavctl_all():
    names = _exported_names_in_docs()
    assert len(names) == len(set(names))
    assert set(names) == set(hsavctl.__all__)


def test_the_type_stub_declares_every_exported_name_and_each_resolves():
    import ast
    import importlib

    stub = ast.parse((REPO / "hsavctl/__init__.pyi").read_text())
    declared = {}
    for node in stub.body:
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                assert alias.asname == alias.name  # an explicit re-export
                declared[alias.name] = node.module
        elif isinstance(node, ast.AnnAssign):
            declared[node.target.id] = None
    assert set(declared) - {"__all__"} == set(hsavctl.__all__)
    for name, module in declared.items():
        if module is not None:  # the stub names the object the lazy attribute returns
            assert getattr(importlib.import_module(module), name) is getattr(hsavctl, name)
    assert (REPO / "hsavctl/py.typed").is_file()
