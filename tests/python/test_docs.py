"""The worked example of docs/python.md runs as written (in a temporary folder)."""

import os
import pathlib
import re
import subprocess
import sys

from conftest import SOURCE_DIR


def test_docs_python_md_example_runs(tmp_path):
    text = (SOURCE_DIR / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 4
    (tmp_path / "examples").symlink_to(SOURCE_DIR / "examples")
    script = tmp_path / "example.py"
    script.write_text("\n".join(blocks))
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    for figure in ("stiffness.png", "fit.png", "controller.png"):
        assert (tmp_path / figure).stat().st_size > 1000, figure
