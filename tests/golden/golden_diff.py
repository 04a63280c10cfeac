#!/usr/bin/env python3
"""The golden outputs' reference numbers, and a readable report of what moved.

examples.sha256 decides whether a golden output is bit-identical (check_examples.sh); this
script says, for an output that is not, which columns and rows moved and by how much. It keeps,
per output, a compact reference in tests/golden/numbers/ (written with check_examples.sh --write):

- a CSV output: a JSON file NAME.json with its comment lines, header and row count; per column
  a hash of the whole column and its min, max and mean over every row; every row's short hash
  (12 bits, two base64 characters: enough to find the first row that moved); and the full text of
  up to 41 rows spaced evenly from the first to the last (as SUNDIALS' answer files hold the
  output at chosen times);
- a TOML output (a run record, fitted.toml, tuned.toml): the file itself.

The report names, per output: whether the SHA-256 matches; the rows (count, first row that
moved, how many moved); and per column that moved its max abs and rel difference over the
stored rows (with the row and t), the first stored row that moved, the change of its min, max
and mean over all rows, and whether the change is within a tolerance (default rtol 1e-8 and atol
1e-10 times the column's largest magnitude: round-off) or beyond it. For a TOML output: every key
that changed, with old and new value and the difference of numbers. The tolerance only labels
the changes: the pass criterion stays bit-identity (check_examples.sh).

usage:
  golden_diff.py write REF_DIR FILE...                  # (re)write the references of FILEs
  golden_diff.py compare REF_DIR FILE... [--rtol R] [--atol A]
                                                        # report; exit 1 when any FILE moved
  golden_diff.py check-refs REF_DIR SHA256_FILE          # every reference is of the recorded output
Only the Python standard library (python3 from Debian 12: 3.11, tomllib).
"""
import base64
import hashlib
import json
import math
import os
import sys
import tomllib

SAMPLE_ROWS = 41
ROW_HASH_CHARS = 2  # base64 characters per row: 12 bits
ROW_HASH_LINE = 64  # rows per string of the row hash list (readable diffs of the JSON)


def sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def ref_path(ref_dir, name):
    return os.path.join(ref_dir, name + (".json" if name.endswith(".csv") else ""))


# ---------------------------------------------------------------- CSV


def read_csv(path):
    """(comment lines, header fields, data lines) of a CSV as tcpfinger writes it."""
    with open(path, encoding="utf-8", newline="") as f:
        lines = f.read().split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    comments = []
    while lines and lines[0].startswith("#"):
        comments.append(lines.pop(0))
    header = lines.pop(0).split(",") if lines else []
    return comments, header, lines


def number(field):
    try:
        return float(field)
    except ValueError:
        return None


def row_hash(line):
    d = hashlib.blake2b(line.encode(), digest_size=3).digest()
    return base64.b64encode(d).decode()[:ROW_HASH_CHARS]


def column_stats(values):
    """min, max, mean of the numbers of a column (finite ones), or None for a text column."""
    nums = [v for v in (number(x) for x in values) if v is not None and math.isfinite(v)]
    if not nums:
        return None
    return {"min": min(nums), "max": max(nums), "mean": math.fsum(nums) / len(nums)}


def column_hash(values):
    return hashlib.blake2b("\n".join(values).encode(), digest_size=8).hexdigest()


def sample_indices(n):
    if n <= SAMPLE_ROWS:
        return list(range(n))
    return sorted({round(i * (n - 1) / (SAMPLE_ROWS - 1)) for i in range(SAMPLE_ROWS)})


def csv_summary(path):
    comments, header, lines = read_csv(path)
    cols = [[] for _ in header]
    for line in lines:
        fields = line.split(",")
        for c in range(len(header)):
            cols[c].append(fields[c] if c < len(fields) else "")
    columns = []
    for name, values in zip(header, cols):
        columns.append({"name": name, "hash": column_hash(values), "stats": column_stats(values)})
    hashes = "".join(row_hash(l) for l in lines)
    step = ROW_HASH_LINE * ROW_HASH_CHARS
    return {
        "file": os.path.basename(path),
        "sha256": sha256_file(path),
        "comments": comments,
        "header": header,
        "rows": len(lines),
        "columns": columns,
        "row_hashes": [hashes[i:i + step] for i in range(0, len(hashes), step)],
        "sample": [[i, lines[i]] for i in sample_indices(len(lines))],
    }, lines


def write_ref(ref_dir, path):
    name = os.path.basename(path)
    if name.endswith(".csv"):
        summary, _ = csv_summary(path)
        text = json.dumps(summary, indent=1) + "\n"
        with open(ref_path(ref_dir, name), "w", encoding="utf-8") as f:
            f.write(text)
    else:
        with open(path, "rb") as src, open(ref_path(ref_dir, name), "wb") as dst:
            dst.write(src.read())


def fmt(x):
    return f"{x:.3g}" if isinstance(x, float) else str(x)


def compare_csv(ref, path, rtol, atol):
    """Report lines for a CSV against its reference; [] when it is bit-identical."""
    now, lines = csv_summary(path)
    out = []
    if now["sha256"] == ref["sha256"]:
        return out
    out.append(f"{ref['file']}: SHA-256 differs (recorded {ref['sha256'][:12]}..., "
               f"now {now['sha256'][:12]}...)")
    if now["comments"] != ref["comments"]:
        out.append("  comment lines changed:")
        out += [f"    - {c}" for c in ref["comments"] if c not in now["comments"]]
        out += [f"    + {c}" for c in now["comments"] if c not in ref["comments"]]
    if now["header"] != ref["header"]:
        gone = [c for c in ref["header"] if c not in now["header"]]
        new = [c for c in now["header"] if c not in ref["header"]]
        out.append(f"  header changed: columns gone {gone or 'none'}, new {new or 'none'}"
                   + ("" if gone or new else " (the same columns in another order)"))
    # rows: the first that moved (row hashes), how many
    ref_h = "".join(ref["row_hashes"])
    now_h = "".join(now["row_hashes"])
    k = ROW_HASH_CHARS
    n_ref, n_now = ref["rows"], now["rows"]
    moved = [i for i in range(min(n_ref, n_now)) if ref_h[i * k:(i + 1) * k] != now_h[i * k:(i + 1) * k]]
    t_col = now["header"].index("t") if "t" in now["header"] else None

    def where(i):
        if t_col is None or i >= len(lines):
            return f"row {i}"
        f = lines[i].split(",")
        return f"row {i} (t = {f[t_col]})" if t_col < len(f) else f"row {i}"

    rows_line = f"  rows: {n_ref} recorded, {n_now} now"
    if moved:
        rows_line += f"; first row that moved: {where(moved[0])}; {len(moved)} of {min(n_ref, n_now)} rows moved"
    elif n_ref == n_now:
        rows_line += "; no row moved"
    out.append(rows_line)
    # columns: the whole column's hash says whether it moved; the stored rows say by how much
    ref_cols = {c["name"]: c for c in ref["columns"]}
    now_cols = {c["name"]: c for c in now["columns"]}
    ref_rows = {i: line.split(",") for i, line in ref["sample"]}
    same, table = [], []
    for c_now, name in enumerate(now["header"]):
        if name not in ref_cols:
            continue
        rc, nc = ref_cols[name], now_cols[name]
        if rc["hash"] == nc["hash"]:
            same.append(name)
            continue
        c_ref = ref["header"].index(name)
        st_r, st_n = rc["stats"], nc["stats"]
        scale = max(abs(st_r["min"]), abs(st_r["max"])) if st_r else 0.0
        max_abs, max_rel, at, first, beyond, texts = 0.0, 0.0, None, None, False, 0
        for i, fields in ref_rows.items():
            if i >= len(lines):
                continue
            f_now = lines[i].split(",")
            a = fields[c_ref] if c_ref < len(fields) else ""
            b = f_now[c_now] if c_now < len(f_now) else ""
            if a == b:
                continue
            if first is None:
                first = i
            x, y = number(a), number(b)
            if x is None or y is None or not (math.isfinite(x) and math.isfinite(y)):
                texts += 1
                beyond = True
                continue
            d = abs(y - x)
            r = d / abs(x) if x != 0 else math.inf
            if d > max_abs:
                max_abs, at = d, i
            max_rel = max(max_rel, r)
            if d > atol * scale + rtol * abs(x):
                beyond = True
        stats = ""
        if st_r and st_n:
            stats = ", ".join(f"{k_} {fmt(st_n[k_] - st_r[k_])}" for k_ in ("min", "max", "mean"))
        if first is None:
            at_rows = f"change of min, max, mean: {stats}"
            if st_r and st_n:
                at_rows += f" (of the sum: {fmt((st_n['mean'] - st_r['mean']) * n_now)})"
            verdict = "moved only between the stored rows"
        else:
            at_rows = (f"max abs diff {fmt(max_abs)}" + (f" at {where(at)}" if at is not None else "")
                       + f", max rel diff {fmt(max_rel)}, first stored row that moved: {where(first)}")
            if texts:
                at_rows += f", {texts} stored value(s) not comparable as numbers"
            if stats:
                at_rows += f"; change of min, max, mean: {stats}"
            verdict = "BEYOND tolerance" if beyond else "within tolerance"
        table.append(f"    {name}: {verdict}: {at_rows}")
    out.append(f"  columns that moved: {len(table)} of {len(now['header'])} "
               f"(tolerance: rtol {rtol:g}, atol {atol:g} x the column's largest magnitude; "
               f"max over the {len(ref_rows)} stored rows)")
    out += table
    if same:
        out.append(f"  columns bit-identical: {', '.join(same)}")
    return out


# ---------------------------------------------------------------- TOML


def flatten(value, prefix=""):
    if isinstance(value, dict):
        for k, v in value.items():
            yield from flatten(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for i, v in enumerate(value):
            yield from flatten(v, f"{prefix}[{i}]")
    else:
        yield prefix, value


def numbers_of(v):
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return [float(v)]
    if isinstance(v, list):
        out = []
        for x in v:
            n = numbers_of(x)
            if n is None:
                return None
            out += n
        return out
    return None


def compare_toml(ref_file, path, rtol, atol):
    name = os.path.basename(path)
    a, b = sha256_file(ref_file), sha256_file(path)
    if a == b:
        return []
    out = [f"{name}: SHA-256 differs (recorded {a[:12]}..., now {b[:12]}...)"]
    try:
        with open(ref_file, "rb") as f:
            old = dict(flatten(tomllib.load(f)))
        with open(path, "rb") as f:
            new = dict(flatten(tomllib.load(f)))
    except tomllib.TOMLDecodeError as e:
        return out + [f"  not TOML ({e}): compare the text"]
    for key in sorted(set(old) | set(new)):
        if key not in new:
            out.append(f"  {key}: gone (was {old[key]!r})")
        elif key not in old:
            out.append(f"  {key}: new ({new[key]!r})")
        elif old[key] != new[key] or type(old[key]) != type(new[key]):
            x, y = numbers_of(old[key]), numbers_of(new[key])
            line = f"  {key}: {old[key]!r} -> {new[key]!r}"
            if x is not None and y is not None and len(x) == len(y):
                d = max(abs(q - p) for p, q in zip(x, y))
                r = max((abs(q - p) / abs(p) if p else (math.inf if q != p else 0.0))
                        for p, q in zip(x, y))
                tol = all(abs(q - p) <= atol * abs(p) + rtol * abs(p) for p, q in zip(x, y))
                line += f" (max abs diff {fmt(d)}, rel {fmt(r)}, {'within' if tol else 'BEYOND'} tolerance)"
            out.append(line)
    if len(out) == 1:
        out.append("  the same keys and values (only the layout or comments changed)")
    return out


# ---------------------------------------------------------------- commands


def compare(ref_dir, files, rtol, atol):
    moved = False
    for path in files:
        name = os.path.basename(path)
        ref_file = ref_path(ref_dir, name)
        if not os.path.exists(ref_file):
            print(f"{name}: no reference in {ref_dir} (a new output: check_examples.sh --write)")
            moved = True
            continue
        if name.endswith(".csv"):
            with open(ref_file, encoding="utf-8") as f:
                report = compare_csv(json.load(f), path, rtol, atol)
        else:
            report = compare_toml(ref_file, path, rtol, atol)
        if report:
            moved = True
            print("\n".join(report))
        else:
            print(f"{name}: bit-identical")
    return 1 if moved else 0


def check_refs(ref_dir, sums_file):
    """Every output of the SHA-256 file has a reference of that very output, and no other."""
    problems = []
    names = set()
    with open(sums_file, encoding="utf-8") as f:
        for line in f:
            sha, name = line.split()
            names.add(name)
            ref_file = ref_path(ref_dir, name)
            if not os.path.exists(ref_file):
                problems.append(f"{name}: no reference")
                continue
            if name.endswith(".csv"):
                with open(ref_file, encoding="utf-8") as g:
                    recorded = json.load(g)["sha256"]
            else:
                recorded = sha256_file(ref_file)
            if recorded != sha:
                problems.append(f"{name}: the reference is of another output than {sums_file} records")
    for f in os.listdir(ref_dir):
        name = f[:-5] if f.endswith(".csv.json") else f
        if name not in names:
            problems.append(f"{f}: a reference of no recorded output")
    for p in problems:
        print(f"golden references: {p} (rewrite both: check_examples.sh CLI SOURCE_DIR --write)")
    return 1 if problems else 0


def main(argv):
    args, rtol, atol = [], 1e-8, 1e-10
    it = iter(argv[1:])
    for a in it:
        if a == "--rtol":
            rtol = float(next(it))
        elif a == "--atol":
            atol = float(next(it))
        else:
            args.append(a)
    if len(args) >= 2 and args[0] == "write":
        os.makedirs(args[1], exist_ok=True)
        for p in args[2:]:
            write_ref(args[1], p)
        return 0
    if len(args) >= 2 and args[0] == "compare":
        return compare(args[1], args[2:], rtol, atol)
    if len(args) == 3 and args[0] == "check-refs":
        return check_refs(args[1], args[2])
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
