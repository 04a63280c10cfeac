"""The command line's guarantees on the Python paths (issue 26): writes get the clash checks of
every command, bad arguments are exceptions (never a crash), inputs are bounded, and Ctrl-C
stops a long call promptly with KeyboardInterrupt."""

import os
import pathlib
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES, error_line

SMALL = """
[input]
type = "constant"
value = 0.5
[simulation]
duration = 0.05
output_dt = 0.01
"""

CSV_INPUT = """
[input]
quantity = "force"
type = "csv"
file = "u.csv"
time_column = "t"
value_column = "F"
[simulation]
duration = 0.05
output_dt = 0.01
"""


def write(path, text):
    path.write_text(text)
    return path


def run_python(code, cwd, timeout=120):
    """Runs `code` in a fresh interpreter (a crash there cannot take pytest down)."""
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


# --- the clash checks of writes (issue 26, High 2) -------------------------------------------


def test_result_writes_refuse_the_config_and_its_csv(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "u.csv", "t,F\n0,0.5\n1,0.5\n")
    config = write(tmp_path / "c.toml", CSV_INPUT)
    res = tcpfinger.simulate(tcpfinger.load("c.toml"))
    before = {p: p.read_bytes() for p in (config, tmp_path / "u.csv")}
    # the command line's message for the same clash, "simulate" named "Result.to_csv"
    cli_line = error_line(cli("simulate", "c.toml", "-o", "c.toml", cwd=tmp_path,
                              check=False).stderr)
    assert cli_line == ("simulate: -o c.toml would overwrite the input config c.toml: write the "
                        "output to another file")
    with pytest.raises(tcpfinger.InputError) as e:
        res.to_csv("c.toml")
    assert str(e.value) == cli_line.replace("simulate: -o", "Result.to_csv: path")
    with pytest.raises(tcpfinger.InputError, match=r"^Result\.to_csv: path u\.csv would overwrite "
                                                   r"the input CSV .*u\.csv \(of c\.toml\)"):
        res.to_csv("u.csv")
    with pytest.raises(tcpfinger.InputError, match=r"^Result\.to_mat: path u\.csv would overwrite"):
        res.to_mat("u.csv")
    # the run record beside OUT: c.mat's record is c.config.toml, not the config; but OUT c
    # with record=False is the config itself
    with pytest.raises(tcpfinger.InputError, match="would overwrite the input config"):
        res.to_csv("c.toml", record=False)
    # a hard link and another spelling of the config are the same file
    os.link(config, tmp_path / "hard.toml")
    with pytest.raises(tcpfinger.InputError, match=r"path hard\.toml would overwrite"):
        res.to_csv("hard.toml", record=False)
    with pytest.raises(tcpfinger.InputError, match=r"path \./sub/\.\./c\.toml would overwrite"):
        (tmp_path / "sub").mkdir()
        res.to_csv("./sub/../c.toml")
    # also after a change of the current folder: the inputs are where they were read
    monkeypatch.chdir(tmp_path / "sub")
    with pytest.raises(tcpfinger.InputError, match=r"path \.\./c\.toml would overwrite"):
        res.to_csv("../c.toml")
    assert {p: p.read_bytes() for p in before} == before
    res.to_csv("ok.csv")  # a file of its own is written, with its record
    assert (tmp_path / "sub" / "ok.config.toml").exists()


def test_result_write_refuses_to_replace_its_run_record_config(tmp_path, monkeypatch):
    # the config is a run record r.config.toml: to_csv("r.csv") would write its record there
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "r.config.toml", SMALL)
    res = tcpfinger.simulate(tcpfinger.load("r.config.toml"))
    before = (tmp_path / "r.config.toml").read_bytes()
    with pytest.raises(tcpfinger.InputError) as e:
        res.to_csv("r.csv")
    assert str(e.value) == ("Result.to_csv: the run record r.config.toml (beside path r.csv) "
                            "would overwrite the input config r.config.toml: write the output to "
                            "another file")
    with pytest.raises(tcpfinger.InputError, match="the run record r.config.toml"):
        res.to_mat("r.mat")
    assert (tmp_path / "r.config.toml").read_bytes() == before
    assert not (tmp_path / "r.csv").exists() and not (tmp_path / "r.mat").exists()
    res.to_csv("r.csv", record=False)  # no record: nothing is replaced
    assert (tmp_path / "r.config.toml").read_bytes() == before


def test_fit_write_refuses_inputs_and_shared_names(tmp_path, monkeypatch):
    folder = tmp_path / "fit"
    folder.mkdir()
    for name in ("fit_power.toml", "measured_0.5W.csv", "measured_1.0W.csv", "measured_1.5W.csv"):
        (folder / name).write_bytes((EXAMPLES / "fit" / name).read_bytes())
    monkeypatch.chdir(folder)
    table = {
        "parameters": [{"name": "finger.stiffness[0]", "start": 0.007, "min": 1e-4, "max": 0.1}],
        "experiment": [{
            "file": "measured_1.0W.csv", "signals": ["q1"], "angle_unit": "deg",
            "input": {"quantity": "power", "type": "step", "value": 1.0, "t0": 0.0, "t1": 2.0},
        }],
        "starts": 1,
    }
    res = tcpfinger.fit(tcpfinger.load("fit_power.toml"), table, threads=1)
    measured = (folder / "measured_1.0W.csv").read_bytes()
    with pytest.raises(tcpfinger.InputError,
                       match=r"^FitResult\.write: residuals measured_1\.0W\.csv would overwrite "
                             r"the experiment file .*measured_1\.0W\.csv"):
        res.write(residuals="measured_1.0W.csv")
    with pytest.raises(tcpfinger.InputError) as e:
        res.write(output="x.toml", report="x.toml")
    assert str(e.value) == ("FitResult.write: output x.toml and report x.toml are the same file: "
                            "give each output its own name")
    with pytest.raises(tcpfinger.InputError, match="output fit_power.toml would overwrite the "
                                                   "input config fit_power.toml"):
        res.write(output="fit_power.toml", report="fit.json")
    assert (folder / "measured_1.0W.csv").read_bytes() == measured
    assert not (folder / "x.toml").exists() and not (folder / "fit.json").exists()
    res.write(output="fitted.toml", report="fit.json", residuals="res.csv")
    assert all((folder / n).exists() for n in ("fitted.toml", "fit.json", "res.csv"))


def test_sweep_and_sensitivity_writes_refuse_their_inputs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    config = write(tmp_path / "s.toml", SMALL + textwrap.dedent("""
        [sweep]
        method = "grid"
        outputs = ["final_q1"]
        [[sweep.parameters]]
        path = "finger.stiffness[0]"
        values = [0.01, 0.02]
        [sensitivity]
        outputs = ["final_q1"]
        parameters = ["finger.stiffness[0]"]
        """))
    before = config.read_bytes()
    cfg = tcpfinger.load("s.toml")
    runs = tcpfinger.sweep(cfg)
    sens = tcpfinger.sensitivity(cfg)
    for what, call in [("Runs.to_csv", lambda: runs.to_csv("s.toml")),
                       ("Runs.to_mat", lambda: runs.to_mat("s.toml")),
                       ("Sensitivity.to_csv", lambda: sens.to_csv("s.toml")),
                       ("Sensitivity.to_json", lambda: sens.to_json("s.toml")),
                       ("Sensitivity.to_mat", lambda: sens.to_mat("s.toml")),
                       ("Runs.to_csv", lambda: sens.runs.to_csv("s.toml"))]:
        with pytest.raises(tcpfinger.InputError,
                           match=rf"^{what}: path s\.toml would overwrite the input config"):
            call()
    assert config.read_bytes() == before
    assert runs.to_csv("runs.csv") == (tmp_path / "runs.csv").read_text()


# --- no crash on bad arguments (issue 26, High 4) --------------------------------------------

CRASH_CASES = {
    "simulate(None)": "tcpfinger.simulate(None)",
    "Simulator(None)": "tcpfinger.Simulator(None)",
    "sweep(None)": "tcpfinger.sweep(None)",
    "fit(None)": "tcpfinger.fit(None)",
    "sensitivity(None)": "tcpfinger.sensitivity(None)",
    "dynamics(None)": "tcpfinger.dynamics(None, [0, 0, 0], [0, 0, 0], [0, 0, 0])",
    "inverse_dynamics(None)": "tcpfinger.inverse_dynamics(None, [0, 0, 0], [0, 0, 0], [0, 0, 0])",
    "mass_matrix(None)": "tcpfinger.mass_matrix(None, [0, 0, 0])",
    "coriolis_torques(None)": "tcpfinger.coriolis_torques(None, [0, 0, 0], [0, 0, 0])",
    "potential_gradient(None)": "tcpfinger.potential_gradient(None, [0, 0, 0])",
    "joint_positions(None)": "tcpfinger.joint_positions(None, [0, 0, 0])",
    "tendon_torques(None)": "tcpfinger.tendon_torques(None, 1.0)",
    "a dict that contains itself": "d = {'input': {'type': 'constant', 'value': 1.0}}\n"
                                   "d['finger'] = d\ntcpfinger.Config(d)",
    "a table that contains itself": "d = {'type': 'constant', 'value': 1.0}\n"
                                    "d['x'] = d\ntcpfinger.Config({'input': d})",
    "a list that contains itself": "v = [0.01, 0.02]\nv.append(v)\n"
                                   "tcpfinger.Config({'finger': {'stiffness': v}})",
    "a list nested 1e5 deep": "v = 0.01\nfor _ in range(100000): v = [v]\n"
                              "tcpfinger.Config({'finger': {'stiffness': v}})",
    "a dict nested 1e5 deep": "v = {}\nfor _ in range(100000): v = {'a': v}\n"
                              "tcpfinger.Config({'finger': v})",
    "set with a dict that contains itself": "d = {}\nd['x'] = d\ncfg.set(d)",
    "Result.__new__": "tcpfinger.Result.__new__(tcpfinger.Result)['q1']",
    "Runs.__new__": "tcpfinger.Runs.__new__(tcpfinger.Runs)",
    "FitResult.__new__": "tcpfinger.FitResult.__new__(tcpfinger.FitResult)",
    "Sensitivity.__new__": "tcpfinger.Sensitivity.__new__(tcpfinger.Sensitivity)",
    "SolverStats.__new__": "tcpfinger.SolverStats.__new__(tcpfinger.SolverStats)",
    "Config.__new__ then a method": "tcpfinger.Config.__new__(tcpfinger.Config).to_toml()",
    "Config.__new__ then set": "tcpfinger.Config.__new__(tcpfinger.Config).set('x', 1.0)",
    "Config.__new__ run": "tcpfinger.simulate(tcpfinger.Config.__new__(tcpfinger.Config))",
    "Simulator.__new__ then step":
        "tcpfinger.Simulator.__new__(tcpfinger.Simulator).step(1.0, 0.01)",
    "Simulator.__new__ then t": "tcpfinger.Simulator.__new__(tcpfinger.Simulator).t",
    "times of None entries": "tcpfinger.simulate(cfg, times=[0.0, None])",
    "times a string": "tcpfinger.simulate(cfg, times='0.0')",
    "times nested 1e5 deep": "v = 0.0\nfor _ in range(100000): v = [v]\n"
                             "tcpfinger.simulate(cfg, times=v)",
    "dynamics q nested": "v = [0.0]\nv.append(v)\ntcpfinger.dynamics(cfg, v, [0, 0, 0], [0, 0, 0])",
    "dynamics q nan": "tcpfinger.dynamics(cfg, [float('nan'), 0, 0], [0, 0, 0], [0, 0, 0])",
    "threads a float": "tcpfinger.sweep(cfg, threads=1.5)",
    "threads huge": "tcpfinger.sweep(cfg, threads=10**40)",
    "starts a string": "tcpfinger.fit(cfg, starts='3')",
    "callback not callable": "tcpfinger.fit(cfg, callback=3)",
    "set a huge int": "cfg.set('finger.stiffness[0]', 10**400)",
    "set a string": "cfg.set('finger.stiffness[0]', 'x')",
    "set a non-string key": "cfg.set({1: 0.01})",
    "bad pickle state": "tcpfinger._tcpfinger._config_from_state((1, 2))",
    "bad pickle state types": "tcpfinger._tcpfinger._config_from_state((1, 2, 3))",
}


def test_bad_arguments_raise_instead_of_crashing(tmp_path):
    # every case in one interpreter: each prints the exception it raised; a crash ends the run
    code = ["import tcpfinger, warnings", "warnings.simplefilter('ignore')",
            f"cfg = tcpfinger.parse('''{SMALL}''')"]
    for name, case in CRASH_CASES.items():
        code.append("try:")
        code += ["    " + line for line in case.splitlines()]
        code.append(f"    print({name!r}, 'no exception', flush=True)")
        code.append("except Exception as e:")
        code.append(f"    print({name!r}, '|', type(e).__name__, '|', repr(str(e)), flush=True)")
    p = run_python("\n".join(code), tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    lines = {}
    for line in p.stdout.splitlines():
        name, kind, message = line.split(" | ", 2)
        lines[name] = [kind, eval(message)]
    assert set(lines) == set(CRASH_CASES), p.stdout
    for name, (kind, message) in lines.items():
        assert kind in ("TypeError", "InputError"), (name, kind, message)
        assert message.strip(), name
    assert lines["simulate(None)"][0] == "TypeError"
    assert "Invoked with: None" in lines["simulate(None)"][1]
    assert lines["a dict that contains itself"] == [
        "InputError", "<dict>: finger: the value contains itself"]
    assert lines["a list that contains itself"] == [
        "InputError", "<dict>: finger.stiffness[2]: the value contains itself"]
    assert "nested more than 32 deep" in lines["a list nested 1e5 deep"][1]
    assert lines["Result.__new__"] == [
        "TypeError", "tcpfinger.Result: cannot be created directly: simulate(), sweep(), "
                     "sensitivity() and fit() return these objects"]
    assert lines["Config.__new__ then a method"] == [
        "TypeError", "tcpfinger.Config.__new__: an object without __init__ would be "
                     "empty: make one with Config(dict), load(path) or parse(text)"]
    assert lines["Simulator.__new__ then step"][1].endswith("make one with Simulator(config)")
    assert lines["dynamics q nan"] == ["InputError", "dynamics: q[0]: nan is not a finite number"]
    assert lines["threads huge"][0] == "InputError"
    assert lines["set a huge int"][0] == "InputError"


# --- bounded inputs, one cap, finite values (issue 26, Medium) --------------------------------


def test_load_refuses_devices_and_fifos_as_the_cli_does(cli, tmp_path):
    os.mkfifo(tmp_path / "fifo.toml")
    for path in ("/dev/zero", str(tmp_path / "fifo.toml"), str(tmp_path)):
        expected = error_line(cli("simulate", path, check=False).stderr)
        # in a child process: a load that blocked or read forever fails by the timeout
        p = run_python(f"""
            import tcpfinger
            try:
                tcpfinger.load({path!r})
            except tcpfinger.InputError as e:
                print(e)
            """, tmp_path, timeout=60)
        assert p.returncode == 0, p.stderr
        assert p.stdout.strip() == expected
    assert "is a character device, not a regular file: expected a config file" in error_line(
        cli("simulate", "/dev/zero", check=False).stderr)


def test_nul_in_names(tmp_path, monkeypatch):
    # a NUL would cut the name short for the system (small.toml\0x would be small.toml): the
    # path conversion refuses it
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "small.toml", SMALL)
    res = tcpfinger.simulate(tcpfinger.load("small.toml"))
    with pytest.raises(TypeError, match="incompatible function arguments"):
        tcpfinger.load("small.toml\0x")
    with pytest.raises(TypeError, match="incompatible function arguments"):
        res.to_csv("out.csv\0x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["small.toml"]
    # and a NUL in a message is shown, not the end of it
    with pytest.raises(tcpfinger.InputError, match=r"^\\u0000: expected a dict of tables"):
        tcpfinger.Config(res.config, "\0")


def test_simulate_times_capped_as_output_samples(tmp_path):
    cfg = tcpfinger.parse(SMALL)
    # 6e7 sample times (a broadcast view: no 480 MB array is made) are refused before any copy
    times = np.broadcast_to(np.float64(0.0), (60_000_000,))
    with pytest.raises(tcpfinger.InputError,
                       match=r"^<string>: times: 60000000 values, expected at most 5e\+07$"):
        tcpfinger.simulate(cfg, times=times)
    # the cap of simulation.output_dt: the same 5e7
    with pytest.raises(tcpfinger.InputError, match="expected at most 5e7 output samples"):
        tcpfinger.parse(SMALL.replace("output_dt = 0.01", "output_dt = 1e-10"))
    with pytest.raises(tcpfinger.InputError, match=r"times\[1\] = nan: expected a finite number"):
        tcpfinger.simulate(cfg, times=[0.0, float("nan")])


def test_set_refuses_non_finite_values_as_the_file_and_cli_do(cli, tmp_path):
    config = write(tmp_path / "c.toml", SMALL)
    cli_line = error_line(cli("simulate", config, "--set", "finger.stiffness[0]=inf",
                              check=False).stderr)
    assert "expected a finite number" in cli_line
    cfg = tcpfinger.load(config)
    before = cfg.to_toml()
    for value in (float("inf"), float("-inf"), float("nan"), np.float64("inf"), 10**400):
        with pytest.raises(tcpfinger.InputError, match=r"set finger\.stiffness\[0\]: expected a "
                                                       r"finite number"):
            cfg.set("finger.stiffness[0]", value)
        with pytest.raises(tcpfinger.InputError, match="expected a finite number"):
            cfg.set({"finger.damping": value})
    assert cfg.to_toml() == before and "inf" not in before and "nan" not in before
    with pytest.raises(TypeError, match="expected a number, got str"):
        cfg.set("finger.stiffness[0]", "0.01")
    with pytest.raises(TypeError, match="expected a number, got bool"):
        cfg.set("finger.stiffness[0]", True)
    # a dict value: the file's own check
    with pytest.raises(tcpfinger.InputError, match="expected a finite number"):
        tcpfinger.Config({"input": {"type": "constant", "value": float("inf")},
                          "simulation": {"duration": 1.0}})
    assert cfg.set("finger.stiffness[0]", np.float64(0.02)).get("finger.stiffness[0]") == 0.02


def test_tendon_torques_refuse_non_finite_force():
    cfg = tcpfinger.parse(SMALL)
    with pytest.raises(tcpfinger.InputError, match=r"force = inf: expected a finite force in N"):
        tcpfinger.tendon_torques(cfg, float("inf"))
    assert np.isfinite(tcpfinger.tendon_torques(cfg, 1.0)).all()


# --- Ctrl-C (issue 26, Low) -------------------------------------------------------------------

# a child runs a calibration (1/1000 of the job, or a short plan) and then the long job; the
# parent sends SIGINT once the long job has started. The child says how far the job got
# against how long the whole would take (from the calibration); it must end with
# KeyboardInterrupt raised from the call, long before the job would have finished, and the
# module must work afterwards.
INTERRUPT_CHILD = """
import sys, time, tcpfinger, warnings
warnings.simplefilter("ignore")
JOB = sys.argv[1]
BASE = '''
[muscle]
model = "thermal"
[input]
quantity = "power"
type = "sine"
offset = 0.5
amplitude = 0.4
frequency = 2.0
[simulation]
duration = DURATION
output_dt = 0.01
'''

def simulate(duration):
    return tcpfinger.simulate(tcpfinger.parse(BASE.replace("DURATION", str(duration))))

def sweep(samples):
    cfg = tcpfinger.parse(BASE.replace("DURATION", "2.0"))
    return tcpfinger.sweep(cfg, {"method": "random", "samples": samples, "seed": 1,
                                 "outputs": ["final_q1"],
                                 "parameters": [{"path": "finger.stiffness[0]",
                                                 "min": 0.005, "max": 0.02}]}, threads=2)

def sensitivity(percent_runs):
    cfg = tcpfinger.parse(BASE.replace("DURATION", str(percent_runs)))
    return tcpfinger.sensitivity(cfg, {"outputs": ["final_q1"],
                                       "parameters": ["finger.stiffness[0]", "finger.damping[0]"]})

calls = {"simulate": (simulate, 2.0, 2000.0), "sweep": (sweep, 20, 20000),
         "sensitivity": (sensitivity, 2.0, 2000.0)}
if JOB == "fit":
    seen = []
    cfg = tcpfinger.load(sys.argv[2])
    def progress(info):
        seen.append(info["start"])
        if len(seen) == 1:
            print("started", flush=True)
    t0 = time.monotonic()
    try:
        tcpfinger.fit(cfg, starts=10000, threads=1, callback=progress)
        print("finished", flush=True)
    except KeyboardInterrupt:
        print(f"interrupted {max(seen)} 10000 {time.monotonic() - t0:.3f}", flush=True)
else:
    call, small, big = calls[JOB]
    t0 = time.monotonic()
    call(small)
    calibration = time.monotonic() - t0
    print("started", flush=True)
    t0 = time.monotonic()
    try:
        call(big)
        print("finished", flush=True)
    except KeyboardInterrupt:
        elapsed = time.monotonic() - t0
        print(f"interrupted {elapsed:.3f} {calibration * (big / small):.3f}", flush=True)
# the module works on after an interrupt (nothing pending is left behind)
print("after", len(simulate(0.1)), flush=True)
"""


@pytest.mark.parametrize("job", ["simulate", "sweep", "sensitivity", "fit"])
def test_ctrl_c_stops_a_long_call_with_keyboard_interrupt(job, tmp_path):
    script = write(tmp_path / "child.py", INTERRUPT_CHILD)
    args = [sys.executable, str(script), job, str(EXAMPLES / "fit" / "fit_power.toml")]
    child = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    try:
        assert child.stdout.readline().strip() == "started"
        if job != "fit":  # inside the library call (the fit's callback already is)
            import time
            time.sleep(0.5)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=120)
    finally:
        child.kill()
        child.wait()
    assert child.returncode == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("interrupted"), out
    assert lines[1] == ("after 11"), out
    words = lines[0].split()
    if job == "fit":
        start, starts = int(words[1]), int(words[2])
        assert start < starts // 100, out  # stopped in the first 1 % of its starts
    else:
        elapsed, whole = float(words[1]), float(words[2])
        assert elapsed < whole / 10, out  # stopped in the first tenth of the job's time


def test_fit_callback_exception_stops_the_fit_at_once():
    seen = []

    def stop(info):
        seen.append(info)
        raise ValueError("enough")

    cfg = tcpfinger.load(EXAMPLES / "fit" / "fit_power.toml")
    with pytest.raises(ValueError, match="enough"):
        tcpfinger.fit(cfg, starts=50, threads=2, callback=stop)
    assert len(seen) == 1  # not called again, and the other 49 starts did not run
    assert len(tcpfinger.simulate(tcpfinger.parse(SMALL))) == 6  # nothing left pending
