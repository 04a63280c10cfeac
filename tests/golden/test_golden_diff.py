#!/usr/bin/env python3
"""The golden diff report names what moved: a golden output run again is bit-identical to its
reference numbers (tests/golden/numbers), and copies of it perturbed at known rows and columns
are reported with those rows, columns and differences.

usage: test_golden_diff.py TCPFINGER_CLI SOURCE_DIR
"""
import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile

failures = []


def check(cond, what, report=""):
    if not cond:
        failures.append(what + ("\n--- report:\n" + report if report else ""))


def main():
    cli, src = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    golden = os.path.join(src, "tests", "golden")
    tool = os.path.join(golden, "golden_diff.py")
    refs = os.path.join(golden, "numbers")
    work = tempfile.mkdtemp(prefix="tcpfinger_golden_diff.")
    try:
        os.chdir(work)
        name = "sim_reference_finger_fis"
        example = os.path.join(src, "examples", "reference_finger_fis.toml")
        subprocess.run([cli, "simulate", example, "-o",
                        name + ".csv"], check=True, stderr=subprocess.DEVNULL)
        with open(name + ".config.toml", encoding="utf-8") as f:
            body = "".join(l for l in f if not l.startswith("#"))
        with open(name + ".config.toml", "w", encoding="utf-8") as f:
            f.write(body)

        def compare(*files):
            p = subprocess.run([sys.executable, tool, "compare", refs, *files],
                               capture_output=True, text=True)
            return p.returncode, p.stdout + p.stderr

        # the output as run: bit-identical, exit code 0
        code, report = compare(name + ".csv", name + ".config.toml")
        check(code == 0 and report.count("bit-identical") == 2,
              "the golden output run again is not reported bit-identical", report)

        with open(name + ".csv", encoding="utf-8") as f:
            lines = f.read().split("\n")
        header = lines[0].split(",")
        os.mkdir("moved")

        def perturbed(edits):
            """a copy with edits {(data row, column): function of the old value}"""
            out = list(lines)
            for (row, col), fn in edits.items():
                fields = out[row + 1].split(",")
                c = header.index(col)
                fields[c] = repr(fn(float(fields[c])))
                out[row + 1] = ",".join(fields)
            path = os.path.join("moved", name + ".csv")
            with open(path, "w", encoding="utf-8") as f:
                f.write("\n".join(out))
            return path

        # one value between the stored rows (data row 2345; the stored rows are every 125th)
        code, report = compare(perturbed({(2345, "q2"): lambda v: v + 1e-6}))
        check(code == 1, "a moved output gives exit code 0", report)
        check("SHA-256 differs" in report, "the report does not say the hash differs", report)
        check("first row that moved: row 2345 (t = 2.345)" in report,
              "the report does not name row 2345 as the first that moved", report)
        check("1 of 5001 rows moved" in report, "the report does not count 1 moved row", report)
        check(re.search(r"columns that moved: 1 of 24\b", report) is not None,
              "the report does not count one moved column", report)
        check(re.search(r"^    q2: moved only between the stored rows: .*\(of the sum: 1e-06\)",
                        report, re.M) is not None,
              "the report does not name q2 and its change of 1e-6", report)
        same = re.search(r"columns bit-identical: (.*)", report)
        check(same is not None and "q2" not in same.group(1).split(", ") and
              len(same.group(1).split(", ")) == 23, "the other 23 columns are not bit-identical",
              report)

        # at a stored row (3000): the difference, its row and t, beyond the tolerance; a change
        # of 1e-14 relative at another stored row: within the tolerance; the first row that
        # moved is the earlier one
        tip = float(lines[3001].split(",")[header.index("tip_x")])
        code, report = compare(perturbed({(3000, "tip_x"): lambda v: v * (1 + 1e-3),
                                          (1250, "E_kin"): lambda v: v * (1 + 1e-14)}))
        check(code == 1, "a moved output gives exit code 0", report)
        check("first row that moved: row 1250 (t = 1.25)" in report,
              "the report does not name row 1250 as the first that moved", report)
        check(f"    tip_x: BEYOND tolerance: max abs diff {abs(tip) * 1e-3:.3g} at row 3000 (t = 3)"
              in report, "the report does not give tip_x's difference at row 3000", report)
        check(re.search(r"^    E_kin: within tolerance: .* at row 1250 \(t = 1\.25\)", report,
                        re.M) is not None,
              "the report does not call E_kin's change of 1e-14 within tolerance", report)

        # a run record with a changed key: the key, old and new value
        with open(os.path.join("moved", name + ".config.toml"), "w", encoding="utf-8") as f:
            f.write(body.replace("offset = 0.0045", "offset = 0.0046"))
        code, report = compare(os.path.join("moved", name + ".config.toml"))
        check(code == 1 and "tendon.offset: 0.0045 -> 0.0046 (max abs diff 0.0001" in report,
              "the report does not name the changed key tendon.offset", report)

        # references that are not of the recorded outputs are refused
        shutil.copytree(refs, "refs")
        with open(os.path.join("refs", name + ".config.toml"), "a", encoding="utf-8") as f:
            f.write("\n")
        p = subprocess.run([sys.executable, tool, "check-refs", "refs",
                            os.path.join(golden, "examples.sha256")], capture_output=True, text=True)
        check(p.returncode == 1 and name + ".config.toml: the reference is of another output"
              in p.stdout, "a stale reference is not found", p.stdout)
    finally:
        os.chdir("/")
        shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print("FAIL:", f)
    print(f"golden diff report: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
