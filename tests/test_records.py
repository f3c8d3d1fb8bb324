"""The chapter records behind the reproduction page (srkmk.book.records): what a chapter writes,
what the page reads back and renders, and the errors for bad input."""
from __future__ import annotations

import json
import os
import time

import pytest

import srkmk as sk
from srkmk import _jit
import srkmk.book as skb
from srkmk.book import records

from conftest import cpu_model


def chapter_with_claims(folder):
    chapter = skb.Chapter("05_underwater_vehicle", folder / "05_underwater_vehicle", title="The AUV")
    chapter.claim("gEM strong order", "1000 paths", skb.verdict([0.497, 0.522], 0.5), paper=0.5,
                  measured=0.51, lo=0.497, hi=0.522)
    chapter.claim("control: $A = 0$", "400 paths", skb.verdict([0.65, 0.72], None, rule="control"),
                  measured=0.68, lo=0.65, hi=0.72, rule="control", paper="$\\le 1/2$")
    chapter.claim("gSRK1 keeps $C_1$", "one path", "reproduces", measured=8.0e-15, rule="bound",
                  paper="to rounding")
    return chapter


def test_chapter_writes_claims_and_cost(tmp_path):
    started, start = time.gmtime(), time.perf_counter()
    chapter = chapter_with_claims(tmp_path)
    time.sleep(0.05)  # the chapter's work: the clock must count it
    cost = chapter.finish()
    elapsed, ended = time.perf_counter() - start, time.gmtime()
    folder = tmp_path / "05_underwater_vehicle"
    claims = json.loads((folder / "claims.json").read_text())
    assert claims == {"chapter": "05_underwater_vehicle", "title": "The AUV", "claims": chapter.claims}
    assert json.loads((folder / "cost.json").read_text()) == cost
    # the wall time of the chapter, from its creation to finish (seconds, not ms or minutes)
    assert 0.05 <= cost["wall_seconds"] <= elapsed, (cost["wall_seconds"], elapsed)
    assert cost["cpu"] == cpu_model() and cost["cores"] == len(os.sched_getaffinity(0)), cost
    assert len(cost["load"]) == 3 and cost["load"][0] == pytest.approx(os.getloadavg()[0], abs=1.0), cost
    assert cost["numba_cache"] == _jit.cache_state()
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", started), time.strftime("%Y-%m-%dT%H:%M:%SZ", ended)
    assert stamp[0] <= cost["finished"] <= stamp[1], (cost["finished"], stamp)
    (read,) = records.read_chapters(tmp_path)
    assert read["claims"] == chapter.claims and read["cost"] == cost


def test_tables_render_every_row(tmp_path):
    chapter_with_claims(tmp_path).finish()
    chapters = records.read_chapters(tmp_path)
    table = records.claims_table(chapters[0]["claims"]).splitlines()
    assert table[0] == "| claim | paper | measured | verdict | set-up |"
    nbsp = "\u00a0"   # an order and its interval stay on one line
    assert table[2] == f"| gEM strong order | 0.5 | 0.510 [0.497,{nbsp}0.522] | reproduces | 1000 paths |".replace(
        "0.510 [", f"0.510{nbsp}[")
    assert table[3].endswith(f"| 0.680{nbsp}[0.650,{nbsp}0.720] | **control fails** | 400 paths |")
    assert table[4].endswith("| $8.0\\times10^{-15}$ | reproduces | one path |")
    failures = records.failures_table(chapters).splitlines()
    assert len(failures) == 3 and failures[2].startswith("| {doc}`5 <05_underwater_vehicle>` | control")
    assert failures[2].endswith(f"| 0.680{nbsp}[0.650,{nbsp}0.720] | **control fails** | **none** |")
    costs = records.costs_table(chapters).splitlines()
    assert len(costs) == 3 and costs[2].startswith("| The AUV | ")
    text = records.duration_text
    assert [text(s) for s in (0.42, 52.4, 447, 5400, 3 * 86400, 6.3e10)] == \
        ["420 ms", "52.4 s", "7 min 27 s", "1.5 h", "3 days", "2e+03 years"]


def test_failed_rows_are_grouped_by_finding(tmp_path):
    chapter = skb.Chapter("02_truncation", tmp_path / "02_truncation")
    chapter.claim("Theorem 3.2: gSRK1.5 with $q = 1$", "200 paths", skb.verdict([0.95, 1.05], 1.5), paper=1.5,
                  measured=1.0, lo=0.95, hi=1.05, finding="truncation-q1")
    chapter.claim("gEM strong order", "200 paths", skb.verdict([0.49, 0.52], 0.5), paper=0.5, measured=0.5,
                  lo=0.49, hi=0.52, finding="truncation-q1")      # reproduces: not a failure
    chapter.finish()
    chapter_with_claims(tmp_path).finish()   # its failed control names no finding
    chapters = records.read_chapters(tmp_path)
    assert [row["claim"] for row in records.failed_rows(chapters)] == [
        "Theorem 3.2: gSRK1.5 with $q = 1$", "control: $A = 0$"]
    table = records.failures_table(chapters).splitlines()
    assert table[2].endswith("| **does not reproduce** | 1 |") and table[3].endswith("| **none** |")
    text = records.findings_text(chapters)
    assert text.startswith("2 failed rows fall into 1 finding: 1 about the paper's claims, 0 about claims")
    assert "1. **Theorem 3.2's $q = 1$ for gSRK1.5** (1 row):" in text
    assert text.endswith("**1 failed row has no finding:** control: $A = 0$ ({doc}`05_underwater_vehicle`).")
    with pytest.raises(ValueError, match="`finding`"):
        chapter.claim("x", "y", "holds", rule="bound", finding="no such finding")


def test_bad_input(tmp_path):
    chapter = skb.Chapter("x", tmp_path / "x")
    with pytest.raises(ValueError, match="`name`"):
        skb.Chapter("", tmp_path)
    with pytest.raises(ValueError, match="`verdict`"):
        chapter.claim("gEM", "set-up", "consistent", measured=0.5, lo=0.4, hi=0.6)  # not a word of "claim"
    with pytest.raises(ValueError, match="`rule`"):
        chapter.claim("gEM", "set-up", "reproduces", rule="typed")
    with pytest.raises(ValueError, match="order"):
        chapter.claim("gEM", "set-up", "reproduces", measured=0.5)   # an order needs its interval
    with pytest.raises(ValueError, match="`lo` and `hi`"):
        chapter.claim("gEM", "set-up", "reproduces", measured=0.5, lo=0.4, rule="bound")
    with pytest.raises(ValueError, match="`claim`"):
        chapter.claim("|C_1|", "set-up", "reproduces", measured=1e-15, rule="bound")
    with pytest.raises(ValueError, match="`measured`"):
        chapter.claim("C_1", "set-up", "reproduces", measured=float("nan"), rule="bound")
    with pytest.raises(ValueError, match="reserved"):
        skb.save_json(tmp_path, "cost", {})
    with pytest.raises(ValueError, match="`outputs_root`"):
        records.read_chapters(tmp_path / "missing")
    assert chapter.claims == []
