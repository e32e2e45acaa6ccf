"""The README's Python example runs as written, on the files that ship."""

import os

from conftest import ROOT


def test_the_readme_python_example_runs(tmp_path, monkeypatch):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme.split("## Python\n", 1)[1].split("\n## ", 1)[0]
    example = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert "probecut.cut(" in example and "probecut.extract(" in example
    os.symlink(ROOT / "sequences", tmp_path / "sequences")
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(example, scope)
    assert len(scope["lights"]) == 64 and scope["lights"].direction.shape == (64, 3)
    assert (tmp_path / "t.usda").read_text().startswith("#usda 1.0")
