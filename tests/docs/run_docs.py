#!/usr/bin/env python3
"""Runs every command the docs show as runnable and checks that each exits 0.

A fenced block whose info string is `sh runnable` runs whole (bash -e -o pipefail); in a
`console runnable` block each line that starts with `$ ` is a command (the other lines are its
printed output, not checked: timings differ between machines). The blocks of one Markdown
file run in order in one fresh folder holding a copy of examples/, with the CLI first on the
PATH, so a later block may use an earlier one's outputs.

usage: run_docs.py SOURCE_DIR CLI [--list]
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

FENCE = re.compile(r"^```(\w+)[ \t]+runnable[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)


def blocks(path):
    text = open(path, encoding="utf-8").read()
    for m in FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        kind, body = m.group(1), m.group(2)
        if kind == "console":
            cmds = [l[2:] for l in body.splitlines() if l.startswith("$ ")]
            body = "\n".join(cmds) + "\n"
        elif kind not in ("sh", "bash"):
            raise SystemExit(f"{path}:{line}: runnable block of kind '{kind}': expected sh or console")
        yield line, body


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    src, cli = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    pages = [os.path.join(src, "README.md")]
    docs = os.path.join(src, "docs")
    pages += sorted(os.path.join(docs, f) for f in os.listdir(docs) if f.endswith(".md"))
    found = [(p, line, body) for p in pages for line, body in blocks(p)]
    if "--list" in sys.argv:
        for p, line, body in found:
            print(f"{os.path.relpath(p, src)}:{line}\n{body}")
        return 0
    env = dict(os.environ, PATH=os.path.dirname(cli) + os.pathsep + os.environ.get("PATH", ""))
    failures, ran = [], 0
    with tempfile.TemporaryDirectory(prefix="tcpfinger_docs_") as tmp:
        folders = {}
        for page, line, body in found:
            where = f"{os.path.relpath(page, src)}:{line}"
            if page not in folders:
                folders[page] = os.path.join(tmp, os.path.basename(page)[:-3])
                shutil.copytree(os.path.join(src, "examples"), os.path.join(folders[page], "examples"))
            run = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", body], cwd=folders[page], env=env,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
            ran += 1
            if run.returncode != 0:
                tail = (run.stderr.strip().splitlines() or ["(no message)"])[-1]
                failures.append(f"{where}: exit code {run.returncode}: {tail}")
    print(f"run_docs: {ran} runnable blocks in {len(set(p for p, _, _ in found))} pages, {len(failures)} failed")
    for f in failures:
        print("FAILED " + f)
    if ran == 0:
        print("FAILED: no runnable block found (the marker is ```sh runnable or ```console runnable)")
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
