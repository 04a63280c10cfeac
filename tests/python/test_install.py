"""cmake --install gives an importable package; the type stub matches the module."""

import ast
import os
import pathlib
import subprocess
import sys

import pytest
import tcpfinger


def test_installed_package_imports_and_runs(tmp_path):
    build = os.environ.get("TCPFINGER_BUILD_DIR")
    site = os.environ.get("TCPFINGER_PYTHON_INSTALL_DIR")
    if not build or not site:
        pytest.fail("TCPFINGER_BUILD_DIR / TCPFINGER_PYTHON_INSTALL_DIR are not set "
                    "(run with ctest)")
    prefix = tmp_path / "prefix"
    cmake = os.environ.get("TCPFINGER_CMAKE", "cmake")
    subprocess.run([cmake, "--install", build, "--prefix", str(prefix)],
                   check=True, capture_output=True)
    package = prefix / site / "tcpfinger"
    for name in ("__init__.py", "__init__.pyi", "py.typed"):
        assert (package / name).is_file(), name
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(prefix / site)
    code = ("import tcpfinger, sys; "
            "cfg = tcpfinger.Config({'input': {'type': 'constant', 'value': 0.5}, "
            "'simulation': {'duration': 0.1}}); "
            "print(tcpfinger.__file__); print(tcpfinger.simulate(cfg)['q1'].size)")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    where, rows = p.stdout.split()
    assert pathlib.Path(where).is_relative_to(prefix) and int(rows) == 101


def test_type_stub_names_what_the_module_has():
    stub = pathlib.Path(tcpfinger.__file__).with_name("__init__.pyi")
    tree = ast.parse(stub.read_text())
    missing = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not hasattr(tcpfinger, node.name):
            missing.append(node.name)
        if isinstance(node, ast.ClassDef):
            cls = getattr(tcpfinger, node.name, None)
            if cls is None:
                missing.append(node.name)
                continue
            for item in node.body:
                target = getattr(item, "target", None)  # an annotated attribute
                name = getattr(item, "name", None) or getattr(target, "id", None)
                if name and not name.startswith("__") and not hasattr(cls, name):
                    missing.append(f"{node.name}.{name}")
    assert missing == []
    # and the other way round: every public name of the module is in the stub
    stubbed = {getattr(n, "name", None) for n in tree.body}
    assert {n for n in tcpfinger.__all__ if not n.startswith("__")} <= stubbed
