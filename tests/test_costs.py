"""The README's cost table is generated from the benchmark's JSON (``benchmarks/costs.json``,
written by ``python -m srkmk.bench`` and ``python -m srkmk.bench record``), and equals it: the
README's numbers cannot drift from what was measured. Rewrite the table with
``python -m srkmk.bench readme``."""
import json
import sys

import numpy as np
import pytest

from srkmk import _jit
from srkmk.bench import costs
from srkmk.bench.__main__ import main


@pytest.fixture(scope="module")
def record():
    return costs.read(costs.JSON_PATH)


def test_the_json_holds_every_quantity_as_a_median_and_range(record):
    by_name = {q["name"]: q for q in record["quantities"]}
    assert set(costs.MEASURED) <= set(by_name)
    assert set(by_name) <= set(costs.MEASURED) | set(costs.RECORDED)
    for name, q in by_name.items():
        values = np.array(q["values"])
        assert q["n"] == len(values) >= 1, name
        assert q["min"] == values.min() <= q["median"] == np.median(values) <= q["max"] == values.max(), name
        assert q["unit"] == (costs.MEASURED[name][1] if name in costs.MEASURED else costs.SECONDS), name
    ratio = by_name["gSRK1.5 / numpy SRIW1"]
    assert ratio["min"] <= by_name["gSRK1.5"]["median"] / by_name["numpy SRIW1"]["median"] <= ratio["max"]
    machine = record["machine"]
    assert machine["cpu"] and machine["cores"] >= 1 and machine["numba_cache"] in ("cold", "warm", "disabled")


def test_the_readme_table_is_the_json(record):
    block = costs.readme_block(costs.README_PATH.read_text())
    assert block == costs.render(record), "README.md's cost table is stale: run `python -m srkmk.bench readme`"


def test_rewriting_changes_only_the_block(tmp_path, record):
    readme = tmp_path / "README.md"
    readme.write_text(f"# Title\n\nBefore.\n\n{costs.START}\nold table\n{costs.END}\n\nAfter.\n")
    costs.rewrite_readme(record, readme)
    text = readme.read_text()
    assert text.startswith(f"# Title\n\nBefore.\n\n{costs.START}\n") and text.endswith(f"{costs.END}\n\nAfter.\n")
    assert costs.readme_block(text) == costs.render(record)
    with pytest.raises(ValueError, match="costs:start"):
        costs.readme_block("no markers here")


def test_a_recorded_wall_time_joins_the_table(tmp_path, record):
    path = tmp_path / "costs.json"
    path.write_text(json.dumps(record))
    data = costs.record("book-build", [400.0, 430.0, 410.0], "jupyter-book build . -W", path)
    (book,) = [q for q in data["quantities"] if q["name"] == "book-build"]
    assert (book["median"], book["min"], book["max"], book["n"]) == (410.0, 400.0, 430.0, 3)
    assert "| 6 min 50 s | 6 min 40 s – 7 min 10 s | 3 |" in costs.render(costs.read(path))
    assert [q["name"] for q in data["quantities"]][:len(costs.MEASURED)] == list(costs.MEASURED)
    with pytest.raises(ValueError, match="must be one of"):
        costs.record("lunch", [1.0], None, path)


def test_timing_a_command_records_its_wall_time(tmp_path, record):
    path = tmp_path / "costs.json"
    path.write_text(json.dumps(record))
    sleep = [sys.executable, "-c", "import time; time.sleep(0.3)"]
    assert main(["time", "fast-tests", "--json", str(path), "--", *sleep]) == 0
    (fast,) = [q for q in costs.read(path)["quantities"] if q["name"] == "fast-tests"]
    assert 0.3 <= fast["median"] < 60 and fast["n"] == 1 and fast["command"] == " ".join(sleep)
    assert fast["cache"] == _jit.cache_state() and f"{fast['cache']} numba cache |" in costs.render(costs.read(path))
    before = path.read_text()
    assert main(["time", "test-suite", "--json", str(path), "--", sys.executable, "-c", "raise SystemExit(3)"]) == 3
    assert path.read_text() == before   # a failed command records nothing
