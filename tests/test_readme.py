"""The README's Python examples: each block runs on its own, in a fresh interpreter, as a reader
would paste it, and the usage examples give the shapes they say."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)
# appended to each block: the shapes of the arrays it defines, as JSON on the last line
SHAPES = """
import json as _json, numpy as _np
print(_json.dumps({_k: list(_v.shape) for _k, _v in dict(globals()).items()
                   if not _k.startswith("_") and isinstance(_v, _np.ndarray)}))
"""


def test_readme_has_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_block_runs_alone(index, tmp_path):
    """Each python block runs by itself in a fresh interpreter (no names from earlier blocks)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    result = subprocess.run([sys.executable, "-c", BLOCKS[index] + SHAPES], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, f"block {index + 1} of README.md fails on its own:\n{result.stderr[-3000:]}"
    shapes = json.loads(result.stdout.strip().splitlines()[-1])
    stated = stated_shapes(BLOCKS[index])
    assert stated or "sk.solve" not in BLOCKS[index], "a block that solves must state the shape it returns"
    for name, shape in stated.items():
        assert shapes.get(name) == shape, (name, shapes)


def stated_shapes(block: str) -> dict:
    """The shapes a block's comments state, as ``# name: (a, b)``: name -> [a, b]."""
    return {name: [int(n) for n in dims.split(",")]
            for name, dims in re.findall(r"#.*?\b(\w+): \((\d+(?:, \d+)*)\)", block)}


def test_stated_shapes_are_read():
    assert stated_shapes("y = f()   # y: (100, 6), the states\nz = 1  # (paths, 3) -> (paths, 3)") == {"y": [100, 6]}


def test_readme_images_exist():
    images = re.findall(r"!\[[^]]*\]\(([^)]+)\)", README.read_text(encoding="utf-8"))
    assert images, "the README shows Figure 1"
    for image in images:
        assert (ROOT / image).is_file() and (ROOT / image).stat().st_size > 10_000, image
