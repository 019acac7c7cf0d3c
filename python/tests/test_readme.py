"""The Python code of python/README.md and of the top-level README.md runs as written."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

PACKAGE_README = Path(__file__).resolve().parent.parent / "README.md"
TOP_README = PACKAGE_README.parent.parent / "README.md"


@pytest.mark.parametrize("readme", [PACKAGE_README, TOP_README], ids=["python", "top"])
def test_readme_python_blocks_run(
    readme: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    blocks = re.findall(r"```python\n(.*?)```", readme.read_text(), flags=re.S)
    assert blocks, "README.md has no python code block"
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        for code in blocks:
            exec(compile(code, str(readme), "exec"), {"__name__": "__readme__"})
    finally:
        os.chdir(cwd)
    assert "walked" in capsys.readouterr().out
    assert (tmp_path / "stick.png").stat().st_size > 1000
