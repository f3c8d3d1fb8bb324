"""The cost table: one JSON of measured costs, written by the benchmark, and the README's table
generated from it, so that the README's numbers cannot drift from what was measured.

* ``python -m srkmk.bench`` measures the quantities of :data:`MEASURED` and writes
  ``benchmarks/costs.json`` (:func:`write`): the machine (CPU, cores, load before and after,
  numpy, numba, the numba cache, the date) and per quantity its name, label, unit, median,
  min, max, n and the values themselves.
* ``python -m srkmk.bench record NAME SECONDS...`` or ``python -m srkmk.bench time NAME --
  COMMAND...`` adds a wall time measured outside the benchmark (:data:`RECORDED`: the book
  build, the test suites) to the same file (:func:`record`).
* ``python -m srkmk.bench readme`` rewrites the block between :data:`START` and :data:`END` in
  README.md with :func:`render` of the JSON (:func:`rewrite_readme`); ``tests/test_costs.py``
  checks that the two agree.
"""
from __future__ import annotations

import datetime
import json
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from ..book.records import duration_text, machine
from .timing import Spread

ROOT = Path(__file__).resolve().parents[2]
JSON_PATH = ROOT / "benchmarks" / "costs.json"
README_PATH = ROOT / "README.md"
START, END = "<!-- costs:start -->", "<!-- costs:end -->"
RATE, TIMES, SECONDS = "M path-steps/s", "×", "s"

#: name -> (label, unit) of what ``python -m srkmk.bench`` measures (the label's sizes are filled in).
MEASURED = {
    "gEM": ("gEM on the AUV, compiled, {size}", RATE),
    "gSRK1": ("gSRK1 on the AUV, compiled, {size}", RATE),
    "gSRK1.5": ("gSRK1.5 on the AUV, compiled, {size}", RATE),
    "numpy SRIW1": ("numpy SRIW1 on the AUV (`srkmk.bench.baselines`), {size}", RATE),
    "gSRK1.5 / numpy SRIW1": ("gSRK1.5 / numpy SRIW1, round by round", TIMES),
    "gSRK1 on S2": ("gSRK1 on S², m = 3, Mrongowius–Rößler areas, {size}", RATE),
    "import": ("`import srkmk`", SECONDS),
    "first solve, cold": ("first solve of one path, fresh process, empty numba cache", SECONDS),
    "first solve, warm": ("first solve of one path, fresh process, numba cache filled", SECONDS),
    "own numpy, first": ("your own model as numpy callables, first solve ({size})", SECONDS),
    "own numpy, later": ("your own model as numpy callables, later solves", SECONDS),
    "own rows, cold": ("your own model as row functions, first solve, empty numba cache", SECONDS),
    "own rows, cached": ("your own model as row functions, first solve in a later process", SECONDS),
    "own rows, later": ("your own model as row functions, later solves", SECONDS),
}
#: name -> label of the wall times recorded from outside the benchmark.
RECORDED = {
    "book-build": "book build, `jupyter-book build . -W`",
    "test-suite": "all tests, `python -m pytest`",
    "fast-tests": "the library's tests, `python -m pytest -m \"not notebook and not book and not cold\"`",
}


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def _entry(name: str, label: str, unit: str, values) -> dict:
    spread = Spread.of(values)
    return {"name": name, "label": label, "unit": unit, "median": spread.median, "min": spread.min,
            "max": spread.max, "n": spread.n, "values": [float(v) for v in values]}


def machine_record(load_before) -> dict:
    """The machine now (:func:`srkmk.book.records.machine`), with the load before the run, the
    versions of Python, numpy and numba, and the date."""
    now = machine()
    return {"cpu": now["cpu"], "cores": now["cores"], "load_before": list(load_before), "load_after": now["load"],
            "numba_cache": now["numba_cache"], "python": platform.python_version(), "numpy": np.__version__,
            "numba": _version("numba"), "date": _now()}


def read(path=JSON_PATH) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"`path` must be the cost JSON written by `python -m srkmk.bench`, got {str(path)!r}, "
                         f"which does not exist; run the benchmark first.")
    return json.loads(path.read_text())


def write(measured: dict[str, tuple[list, str]], machine_info: dict, command: str, path=JSON_PATH) -> dict:
    """Write the benchmark's quantities ``{name: (values, size text)}`` and the machine to ``path``,
    keeping any recorded wall times already there. Returns the record."""
    missing = set(MEASURED) - set(measured)
    if missing:
        raise ValueError(f"`measured` must hold every quantity of MEASURED; it lacks {sorted(missing)}.")
    path = Path(path)
    kept = [q for q in read(path)["quantities"] if q["name"] in RECORDED] if path.is_file() else []
    quantities = [_entry(name, label.format(size=measured[name][1]), unit, measured[name][0])
                  for name, (label, unit) in MEASURED.items()]
    data = {"srkmk": _version(), "command": command, "machine": machine_info, "quantities": quantities + kept}
    _save(data, path)
    return data


def record(name: str, seconds: list[float], command: str | None = None, path=JSON_PATH,
           cache: str | None = None) -> dict:
    """Add (or replace) the recorded wall time ``name`` (one of :data:`RECORDED`), in seconds,
    with the load and the date now and the numba cache state at the command's start (``cache``,
    as :func:`srkmk._jit.cache_state` gives it, when known), to the JSON at ``path``."""
    if name not in RECORDED:
        raise ValueError(f"`name` must be one of {sorted(RECORDED)}, got {name!r}.")
    path = Path(path)
    data = read(path)
    entry = _entry(name, RECORDED[name], SECONDS, seconds)
    now = machine()
    if now["cpu"] != data["machine"]["cpu"]:
        raise ValueError(f"this machine ({now['cpu']}) is not the benchmark's ({data['machine']['cpu']}): "
                         "record on the machine the table names, or run the benchmark here first.")
    entry.update(date=_now(), load=now["load"], command=command, cache=cache)
    recorded = [q for q in data["quantities"] if q["name"] in RECORDED and q["name"] != name] + [entry]
    data["quantities"] = ([q for q in data["quantities"] if q["name"] not in RECORDED]
                          + sorted(recorded, key=lambda q: list(RECORDED).index(q["name"])))
    _save(data, path)
    return data


def _save(data: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, ensure_ascii=False) + "\n")


def _version(package: str = "srkmk") -> str:
    try:
        return version(package)
    except PackageNotFoundError:
        return "not installed"


def _value(value: float, unit: str) -> str:
    if unit == SECONDS:
        return duration_text(value)
    return f"{value:.2f}{'×' if unit == TIMES else ''}"


def _load(load) -> str:
    return "—" if load is None else f"{load[0]:.2f}"


def render(data: dict) -> str:
    """The Markdown cost table of a cost record (:func:`read`): a line naming the machine, then
    one row per quantity with its median, range and number of runs."""
    m = data["machine"]
    lines = [f"On {m['cpu']} ({m['cores']} cores), {m['date']}, load {_load(m['load_before'])} before and "
             f"{_load(m['load_after'])} after; Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}, "
             f"numba cache {m['numba_cache']} at the start. Medians and min–max over the runs of "
             f"`{data['command']}`, each contender timed in alternated rounds in one process.",
             "",
             "| quantity | median | range | runs |",
             "|---|---|---|---|"]
    for q in data["quantities"]:
        unit = "" if q["unit"] in (SECONDS, TIMES) else f" {q['unit']}"
        label = q["label"] + (f", {q['cache']} numba cache" if q.get("cache") else "")
        lines.append(f"| {label} | {_value(q['median'], q['unit'])}{unit} | "
                     f"{_value(q['min'], q['unit'])} – {_value(q['max'], q['unit'])} | {q['n']} |")
    return "\n".join(lines)


def readme_block(text: str) -> str:
    """What stands between :data:`START` and :data:`END` in ``text`` (stripped)."""
    if text.count(START) != 1 or text.count(END) != 1 or text.index(START) > text.index(END):
        raise ValueError(f"the README must hold one {START} line followed by one {END} line around the cost table.")
    return text[text.index(START) + len(START):text.index(END)].strip()


def rewrite_readme(data: dict, path=README_PATH) -> None:
    """Replace the block between the markers in the README at ``path`` with :func:`render` of ``data``."""
    path = Path(path)
    text = path.read_text()
    readme_block(text)
    head, tail = text[:text.index(START) + len(START)], text[text.index(END):]
    path.write_text(f"{head}\n{render(data)}\n{tail}")


def command_line(argv) -> str:
    """The benchmark's command as a user would type it."""
    return " ".join(["python -m srkmk.bench", *argv]).strip()

