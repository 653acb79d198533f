"""The README's Python example runs as written, from the repository root (where a reader runs
it), and prints what it says it prints."""

import contextlib
import io
import os
import re

from conftest import REPO, require


def example_source():
    text = require(REPO / "README.md").read_text()
    m = re.search(r"<!-- python-example:begin -->\n```python\n(.*?)```\n<!-- python-example:end -->", text, re.S)
    assert m, "README.md has no python-example block"
    return m.group(1)


def test_readme_example_runs(monkeypatch):
    require(REPO.parent / "shared" / "models" / "yolox_nano_416.onnx")
    monkeypatch.chdir(REPO)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(example_source(), "README.md", "exec"), {"__name__": "__readme__"})
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("Session(40 frames, 640x480")
    assert re.fullmatch(r"\d+ superpoints in the map", lines[1]) and not lines[1].startswith("0 ")
    assert re.fullmatch(r"[a-z ]+: p_l \d\.\d\d · p_scale \d\.\d\d · p_map \d\.\d\d = p \d\.\d\d", lines[2])
    ap = {m[0]: float(m[1]) for m in re.findall(r"^(SSD|ALL): AP (\d+\.\d)", out.getvalue(), re.M)}
    assert set(ap) == {"SSD", "ALL"}
    assert lines[-1].startswith("Detection(chair p=")
    assert os.getcwd() == str(REPO)
