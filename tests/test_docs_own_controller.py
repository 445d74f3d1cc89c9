"""docs/your-own-controller.md, executed: its files are written, its commands run and its Python
runs, in order, in an empty folder outside the repository; the shipped example is the page's."""

from __future__ import annotations

import re
import shlex

import pyarrow.parquet as pq

from conftest import REPO

DOC = REPO / "docs" / "your-own-controller.md"
BLOCK = re.compile(r"^ *```(\w+)\n(.*?)^ *```", re.S | re.M)


def _blocks():
    return [(lang, text) for lang, text in BLOCK.findall(DOC.read_text())]


def test_the_page_runs_from_an_empty_file_to_a_monte_carlo_comparison(tmp_path, hsavctl, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ran = []
    for lang, text in _blocks():
        first = text.splitlines()[0]
        if first.startswith("# file: "):
            (tmp_path / first.removeprefix("# file: ").strip()).write_text(text)
        elif lang == "sh":
            for line in text.strip().splitlines():
                args = shlex.split(line)
                assert args[0] == "hsavctl", line
                done = hsavctl(*args[1:])
                assert done.returncode == 0, (line, done.stdout, done.stderr)
                ran.append(args[1])
        elif lang == "python":
            exec(compile(text, str(DOC), "exec"), {})
            ran.append("python")
    assert ran == ["run", "run", "linearize", "python", "sweep", "summarize"]
    cols = pq.read_schema(tmp_path / "results" / "pid-gamma" / "timeseries.parquet").names
    assert cols[-2:] == ["pid_flight_path_angle_ref_rad", "gamma_error_rad"]
    summary = pq.read_table(tmp_path / "results" / "pid-vs-dsc" / "summary.parquet").to_pylist()
    kinds = {row["controller.kind"] for row in summary}
    assert kinds == {"./pid_gamma.py:PidGamma", "dsc-nn"} and len(summary) == 20
    passed = {k: sum(r["pass"] for r in summary if r["controller.kind"] == k) for k in kinds}
    assert passed == {"./pid_gamma.py:PidGamma": 10, "dsc-nn": 3}  # as the page says


def test_the_pages_law_is_the_shipped_example():
    page = {text.splitlines()[0]: text for _, text in _blocks() if text.startswith("# file: ")}
    shipped = (REPO / "examples" / "laws" / "pid_gamma.py").read_text()
    code = page["# file: pid_gamma.py"].split("\n", 1)[1]
    assert code.strip() in shipped
