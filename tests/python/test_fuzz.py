"""A fuzz harness of the Python argument conversion (issue 26, Proof): every public function,
class and method of the module is called with generated arguments (None, wrong types, huge,
nested and self-referencing containers, NaN and inf, empty arrays, wrong shapes, bare __new__
of the classes), in a child interpreter, from a fixed seed. Only the documented exceptions may come
out (TypeError, ValueError and its InputError, SimulationError, and KeyError / AttributeError
of a lookup); a crash (a signal), any other exception or a hang fails the test."""

import ast
import subprocess
import sys

import pytest

HARNESS = r'''
import itertools, os, random, sys, time, warnings
import numpy as np
import tcpfinger

warnings.simplefilter("ignore")
SEED, CALLS = int(sys.argv[1]), int(sys.argv[2])
rng = random.Random(SEED)

SMALL = """
[input]
type = "constant"
value = 0.5
[simulation]
duration = 0.02
output_dt = 0.01
[sweep]
method = "grid"
outputs = ["final_q1"]
[[sweep.parameters]]
path = "finger.stiffness[0]"
values = [0.01, 0.02]
[sensitivity]
outputs = ["final_q1"]
parameters = ["finger.stiffness[0]"]
"""
open("small.toml", "w").write(SMALL)
cfg = tcpfinger.load("small.toml")
result = tcpfinger.simulate(cfg)
runs = tcpfinger.sweep(cfg, threads=1)
sens = tcpfinger.sensitivity(cfg, threads=1)
simulator = tcpfinger.Simulator(cfg)

def self_list():
    v = [0.0, 1.0]
    v.append(v)
    return v

def self_dict():
    d = {"type": "constant", "value": 1.0}
    d["self"] = d
    return d

def deep_list(n=100000):
    v = 0.0
    for _ in range(n):
        v = [v]
    return v

def deep_dict(n=100000):
    v = {}
    for _ in range(n):
        v = {"a": v}
    return v

# the costly ones once (no call changes them)
DEEP_LIST, DEEP_DICT, LONG_LIST = deep_list(), deep_dict(), list(range(100000))
IN_DEEP_DICT = {"a": deep_list()}
HUGE_VIEW = np.broadcast_to(np.float64(0.0), (60_000_000,))

class Weird:
    """An object that claims to be everything and is nothing."""
    def __float__(self): raise ValueError("no float")
    def __index__(self): raise TypeError("no index")
    def __len__(self): return -1
    def __fspath__(self): return 3

# the argument pool: each entry is made anew for every call (a call may change its argument)
POOL = [
    lambda: None, lambda: True, lambda: 0, lambda: -1, lambda: 3, lambda: 10**400,
    lambda: 1.5, lambda: -0.0, lambda: 1e-300, lambda: float("nan"), lambda: float("inf"),
    lambda: -float("inf"), lambda: np.float64("nan"), lambda: np.int64(2), lambda: 1j,
    lambda: "", lambda: "x", lambda: "q1", lambda: "finger.stiffness[0]", lambda: "1/2",
    lambda: "5", lambda: "rk45", lambda: "\x00", lambda: "small.toml", lambda: "/dev/zero",
    lambda: "/dev/null", lambda: "out.csv", lambda: "/no/such/dir/x.csv", lambda: b"x",
    lambda: [], lambda: [1.0, 2.0, 3.0], lambda: [[0.0, 0.0, 0.0]] * 2, lambda: [None, 1],
    lambda: ["a", "b"], lambda: (0.0, 1.0), lambda: LONG_LIST,
    lambda: np.zeros(0), lambda: np.zeros(3), lambda: np.zeros((2, 3)), lambda: np.zeros((0, 3)),
    lambda: np.full(3, np.nan), lambda: np.zeros((3, 3, 3)), lambda: np.arange(5.0),
    lambda: np.array(["a", "b", "c"]), lambda: np.zeros(3, dtype=object),
    lambda: HUGE_VIEW,
    lambda: {}, lambda: {"a": 1}, lambda: {"input": {"type": "constant", "value": 1.0}},
    lambda: {"method": "grid", "outputs": ["final_q1"], "parameters": [{"path": "x"}]},
    lambda: {1: 2}, self_list, self_dict, lambda: DEEP_LIST, lambda: DEEP_DICT,
    lambda: IN_DEEP_DICT,
    lambda: object(), lambda: Weird(), lambda: (lambda *a: None), lambda: print,
    lambda: cfg, lambda: cfg.copy(), lambda: tcpfinger.Config, lambda: result, lambda: runs,
]
# values of the annotated type of a parameter (pybind11's signature line): the calls get past
# the type check to the value checks behind it
TYPED = {
    "float": [0.0, -1.0, 1.5, 1e-300, float("nan"), float("inf"), -float("inf"), 3, True],
    "int": [0, -1, 1, 3, 2**63, -2**63, 10**400, True],
    "bool": [True, False, 0, 1, None],
    "str": ["", "x", "q1", "t", "finger.stiffness[0]", "finger.damping", "muscle.heat_loss",
            "rk45", "bdf", "paper", "full", "5", "7.3", "1/2", "0/0", "3/2", "\x00", "é" * 100],
    "os.PathLike": ["out.csv", "out.mat", "out.toml", "small.toml", "small.config.toml",
                    "/dev/null", "/dev/full", "/dev/zero", ".", "", "/no/such/dir/x.csv",
                    "out.csv\x00x", "small.csv"],
}
TYPED["Optional[os.PathLike]"] = TYPED["os.PathLike"] + [None]


def signature(fn):
    """[(name, annotation, keyword only)] from the first line of a pybind11 docstring."""
    line = (getattr(fn, "__doc__", None) or "").split("\n")[0]
    if "(" not in line:
        return []
    inner = line[line.index("(") + 1:line.rindex(")")] if ")" in line else ""
    params, kw_only = [], False
    for part in inner.split(", "):
        if part.strip() == "*":
            kw_only = True
            continue
        name, _, annotation = part.partition(": ")
        annotation = annotation.split(" = ")[0].strip()
        if name in ("self", "arg0") and params == [] and "tcpfinger" in annotation:
            continue  # the object itself
        params.append((name.strip(), annotation, kw_only))
    return params


def generate(annotation):
    if annotation in TYPED and rng.random() < 0.7:
        return rng.choice(TYPED[annotation])
    if annotation.endswith("Config") and rng.random() < 0.7:
        return cfg.copy()
    return rng.choice(POOL)()

ALLOWED = (TypeError, ValueError, tcpfinger.SimulationError, KeyError, AttributeError)

def targets():
    """(name, callable) for every public function, class and method."""
    out = []
    for name in sorted(dir(tcpfinger)):
        obj = getattr(tcpfinger, name)
        if name.startswith("_") or isinstance(obj, type) and issubclass(obj, BaseException):
            continue
        if callable(obj):
            out.append((name, obj))
    for label, inst in [("Config", cfg.copy()), ("Result", result), ("Runs", runs),
                        ("Sensitivity", sens), ("Simulator", simulator),
                        ("SolverStats", result.stats)]:
        for attr in sorted(dir(type(inst))):
            if attr.startswith("__") and attr not in (
                    "__getitem__", "__getattr__", "__contains__", "__len__", "__iter__",
                    "__new__", "__reduce__", "__getstate__", "__deepcopy__", "__copy__", "__repr__",
                    "__str__", "__init__"):
                continue
            try:
                value = getattr(inst, attr)
            except ALLOWED:
                continue
            if callable(value):
                out.append((f"{label}.{attr}", value))
            else:  # a property: setting it is a call too
                def setter(v, inst=inst, attr=attr):
                    setattr(inst, attr, v)
                out.append((f"{label}.{attr}=", setter))
    return out

TARGETS = targets()
bad = []
counts = {"ok": 0}
deadline = time.monotonic() + 60
SIGNATURES = {name: signature(fn) for name, fn in TARGETS}
for i in range(CALLS):
    name, fn = TARGETS[i % len(TARGETS)]
    params = SIGNATURES[name]
    args, kwargs = [], {}
    if params and rng.random() < 0.8:  # by the signature: a value of the annotated type, mostly
        for pname, annotation, kw_only in params:
            if rng.random() < 0.2:
                continue  # left to its default (or missing)
            value = generate(annotation)
            if kw_only or rng.random() < 0.3:
                kwargs[pname] = value
            else:
                args.append(value)
    else:  # anything, by position
        args = [rng.choice(POOL)() for _ in range(rng.randrange(0, 4))]
        if rng.random() < 0.3:
            kwargs[rng.choice(["path", "times", "threads", "callback", "bogus"])] = \
                rng.choice(POOL)()
    try:
        fn(*args, **kwargs)
        counts["ok"] += 1
    except ALLOWED as e:
        kind = type(e).__name__
        counts[kind] = counts.get(kind, 0) + 1
        if not str(e) and not isinstance(e, (KeyError, AttributeError)):
            bad.append(f"{name}{tuple(repr(a)[:40] for a in args)} {kwargs and list(kwargs)}: "
                       f"{kind} without a message")
    except BaseException as e:  # noqa: B036 - anything else is a finding
        bad.append(f"{name}{tuple(type(a).__name__ for a in args)} {kwargs and list(kwargs)}: "
                   f"{type(e).__name__}: {e}")
    if time.monotonic() > deadline:
        bad.append(f"too slow: {i + 1} calls in 60 s")
        break
print(len(TARGETS), "targets", counts)
for line in bad:
    print("BAD", line)
'''


def run_harness(tmp_path, seed, calls):
    script = tmp_path / "harness.py"
    script.write_text(HARNESS)
    return subprocess.run([sys.executable, str(script), str(seed), str(calls)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("seed", [26, 27])
def test_fuzz_python_argument_conversion(tmp_path, seed):
    # 10000 calls: about 3 s (a slow call would be a finding too: the harness stops at 60 s)
    p = run_harness(tmp_path, seed=seed, calls=10000)
    # a negative return code is a signal: a crash
    assert p.returncode == 0, f"exit {p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-3000:]}"
    summary, *findings = p.stdout.splitlines()
    assert int(summary.split()[0]) > 60, summary  # every public function and method is there
    assert not findings, "\n".join(findings[:40])
    # the generated calls reached both sides: accepted calls, wrong types and refused values
    counts = ast.literal_eval(summary.split(" targets ")[1])
    assert counts["ok"] > 100 and counts["TypeError"] > 100, summary
    assert counts.get("InputError", 0) > 100, summary
