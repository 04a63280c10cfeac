"""MAT-files of simulate, sweep, sensitivity and fit (v5 read back with scipy.io, v7.3 with h5py),
against the CSV and JSON outputs of the same runs."""

import json

import h5py
import numpy as np
import pytest
import scipy.io
import tcpfinger
from conftest import EXAMPLES


def read_csv(path):
    lines = path.read_text().splitlines()
    lines = [line for line in lines if not line.startswith("#")]
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    return header, rows


def load_v5(path):
    return scipy.io.loadmat(path, simplify_cells=True)


def h5_string(f, name):
    return "".join(map(chr, f[name][()].ravel()))


def h5_strings(f, name):
    out = []
    for ref in f[name][()].ravel():
        text = f[ref]
        out.append("".join(map(chr, text[()].ravel())) if text.dtype == np.uint16 else "")
    return out


@pytest.mark.parametrize("config", ["reference_finger_fis.toml", "power_1.0W.toml"])
def test_simulate_mat_v5_and_v73_hold_the_csv_columns_and_the_record(config, cli, tmp_path):
    path = EXAMPLES / config
    cli("simulate", path, "-o", tmp_path / "r.csv")
    cli("simulate", path, "-o", tmp_path / "r5.mat")
    cli("simulate", path, "-o", tmp_path / "r73.mat", "--mat-format", "7.3")
    header, rows = read_csv(tmp_path / "r.csv")
    values = np.array([[float(x) for x in r] for r in rows])
    record = (tmp_path / "r5.config.toml").read_text()
    m = load_v5(tmp_path / "r5.mat")
    assert list(m["column_names"]) == header and list(m["variable_names"]) == header
    assert m["run_record"] == record
    assert m["column_units"][header.index("q1")] == "rad"
    with h5py.File(tmp_path / "r73.mat", "r") as f:
        assert h5_strings(f, "column_names") == header
        assert h5_string(f, "run_record") == (tmp_path / "r73.config.toml").read_text()
        for j, name in enumerate(header):
            assert np.array_equal(m[name], values[:, j]), name           # v5: n x 1 -> (n,)
            assert f[name].shape == (1, len(rows))  # HDF5 holds MATLAB's n x 1 as 1 x n
            assert np.array_equal(f[name][()].ravel(), values[:, j]), name
    # the Python module writes the same variables
    res = tcpfinger.simulate(tcpfinger.load(path))
    res.to_mat(tmp_path / "py.mat")
    p = load_v5(tmp_path / "py.mat")
    for name in header:
        assert np.array_equal(p[name], m[name])


def test_sweep_mat(cli, tmp_path):
    cli("sweep", EXAMPLES / "sweep.toml", "-o", tmp_path / "s.csv")
    cli("sweep", EXAMPLES / "sweep.toml", "-o", tmp_path / "s.mat")
    cli("sweep", EXAMPLES / "sweep.toml", "-o", tmp_path / "s73.mat", "--mat-format", "7.3")
    header, rows = read_csv(tmp_path / "s.csv")
    m = load_v5(tmp_path / "s.mat")
    assert list(m["parameter_variables"]) == [
        "finger_stiffness_0", "muscle_heat_loss", "muscle_thermal_coefficient"]
    assert list(m["parameter_names"]) == header[1:4] and list(m["output_names"]) == header[4:-1]
    assert list(m["output_variables"]) == header[4:-1]
    assert list(m["status"]) == [r[-1] for r in rows]
    assert m["total_runs"] == 64 and m["kind"] == "sweep" and m["shard"] == "1/1"
    variables = ["run"] + list(m["parameter_variables"]) + list(m["output_variables"])
    with h5py.File(tmp_path / "s73.mat", "r") as f:
        for j, var in enumerate(variables):
            column = np.array([float(r[j]) for r in rows])
            assert np.array_equal(m[var], column), var
            assert np.array_equal(f[var][()].ravel(), column), var
        assert h5_strings(f, "status") == [r[-1] for r in rows]
    # the module's Runs.to_mat is the same writer
    tcpfinger.sweep(tcpfinger.load(EXAMPLES / "sweep.toml")).to_mat(tmp_path / "py.mat")
    assert np.array_equal(load_v5(tmp_path / "py.mat")["muscle_heat_loss"], m["muscle_heat_loss"])


def test_sensitivity_mat(cli, tmp_path):
    cli("sensitivity", EXAMPLES / "sensitivity.toml", "-o", tmp_path / "s.csv")
    cli("sensitivity", EXAMPLES / "sensitivity.toml", "-o", tmp_path / "s.mat")
    header, rows = read_csv(tmp_path / "s.csv")
    m = load_v5(tmp_path / "s.mat")
    assert list(m["output"]) == [r[0] for r in rows]
    assert list(m["parameter"]) == [r[2] for r in rows]
    assert m["percent"] == 5.0
    for j, name in enumerate(header):
        if name in ("output", "parameter", "percent"):
            continue
        assert np.array_equal(m[name], [float(r[j]) for r in rows]), name


def test_fit_report_mat(cli, tmp_path):
    config = EXAMPLES / "fit" / "fit_power.toml"
    cli("fit", config, "--report", tmp_path / "fit.json", "-q")
    cli("fit", config, "--report", tmp_path / "fit.mat", "-q")
    report = json.loads((tmp_path / "fit.json").read_text())
    m = load_v5(tmp_path / "fit.mat")
    assert list(m["parameter_names"]) == [p["name"] for p in report["parameters"]]
    pairs = [("value", "value"), ("start", "start"), ("standard_error", "standard_error"),
             ("bound_min", "min"), ("bound_max", "max"),
             ("start_sensitivity", "start_sensitivity")]
    for key, field in pairs:
        assert list(m[key]) == [p[field] for p in report["parameters"]], key
    assert list(m["interval_lower"]) == [p["interval"][0] for p in report["parameters"]]
    assert m["covariance"].tolist() == report["covariance"]
    assert m["final_cost"] == report["cost"]["final"]
    assert m["degrees_of_freedom"] == report["degrees_of_freedom"]
    assert m["converged"] == 1.0
    assert list(m["experiment_names"]) == [e["name"] for e in report["experiments"]]
    # the whole JSON report is in it too (only the wall time differs between the two runs)
    inner = json.loads(m["report_json"])
    assert inner["parameters"] == report["parameters"]
    cli("fit", config, "--report", tmp_path / "fit73.mat", "--mat-format", "7.3", "-q")
    with h5py.File(tmp_path / "fit73.mat", "r") as f:
        assert np.array_equal(f["value"][()].ravel(), m["value"])
        assert np.array_equal(f["covariance"][()].T, m["covariance"])  # column-major in the file


def test_mat_format_errors(cli, tmp_path):
    p = cli("simulate", EXAMPLES / "reference_finger_fis.toml", "-o", tmp_path / "r.mat",
            "--mat-format", "7", check=False)
    assert p.returncode == 2 and "error: --mat-format 7: expected 5 or 7.3" in p.stderr
    res = tcpfinger.simulate(tcpfinger.load(EXAMPLES / "reference_finger_fis.toml"))
    with pytest.raises(tcpfinger.InputError, match=r"^format 4: expected 5 or 7.3"):
        res.to_mat(tmp_path / "r.mat", format="4")
    with pytest.raises(tcpfinger.InputError, match="cannot write output file"):
        res.to_mat(tmp_path / "missing" / "r.mat")
    assert not list(tmp_path.glob(".*tmp*"))  # no temporary file left


def test_to_mat_past_a_file_size_limit_raises_and_keeps_the_old_file(tmp_path):
    """to_mat is the CLI's MAT writer (issue 26: on a full disk it left an unloadable file and
    raised nothing): a write past RLIMIT_FSIZE (SIGXFSZ ignored, as a full disk fails) raises
    InputError naming the file, for both versions, and the previous good file stays."""
    import subprocess
    import sys

    good = tmp_path / "r.mat"
    tcpfinger.simulate(tcpfinger.load(EXAMPLES / "reference_finger_fis.toml")).to_mat(good)
    before = good.read_bytes()
    script = f"""
import resource, signal, tcpfinger
res = tcpfinger.simulate(tcpfinger.load({str(EXAMPLES / "power_1.0W.toml")!r}))
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (65536, resource.RLIM_INFINITY))
for fmt in ("5", "7.3"):
    try:
        res.to_mat({str(good)!r}, format=fmt)
        print(fmt, "no error")
    except tcpfinger.InputError as e:
        print(fmt, e)
"""
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    assert p.stdout.splitlines() == [f"{fmt} {good}: write failed (File too large)"
                                     for fmt in ("5", "7.3")], p.stdout
    assert "HDF5" not in p.stderr, p.stderr
    assert good.read_bytes() == before
    assert not list(tmp_path.glob(".*tmp*"))  # no temporary file left
