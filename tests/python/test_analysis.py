"""fit(), sweep() and sensitivity() give the command line's numbers, bit for bit."""

import json

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES, body


def test_sweep_same_csv_as_cli(cli, tmp_path):
    cli("sweep", EXAMPLES / "sweep.toml", "-o", tmp_path / "cli.csv")
    runs = tcpfinger.sweep(tcpfinger.load(EXAMPLES / "sweep.toml"))
    assert runs.to_csv(tmp_path / "py.csv") == (tmp_path / "cli.csv").read_text()
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert len(runs) == 64 and runs.kind == "sweep" and runs.shard == "1/1"
    assert runs.parameter_names == [
        "finger.stiffness[0]", "muscle.heat_loss", "muscle.thermal_coefficient"]
    assert runs.columns[0] == "run" and runs.columns[-1] == "status"
    assert np.array_equal(runs["run"], np.arange(64))
    assert set(runs.status) == {"ok"} and runs.messages == [""] * 64
    assert np.array_equal(runs["peak_q1"], runs.outputs["peak_q1"])
    assert np.array_equal(runs["finger.stiffness[0]"], runs.parameters["finger.stiffness[0]"])


def test_sweep_threads_seed_shard_and_dict(cli, tmp_path):
    cfg = tcpfinger.load(EXAMPLES / "sweep.toml")
    one = tcpfinger.sweep(cfg, threads=1).to_csv()
    assert tcpfinger.sweep(cfg, threads=2).to_csv() == one
    cli("sweep", EXAMPLES / "sweep.toml", "--seed", "7", "--shard", "2/3",
        "-o", tmp_path / "cli.csv")
    shard = tcpfinger.sweep(cfg, seed=7, shard="2/3")
    assert shard.to_csv() == (tmp_path / "cli.csv").read_text()
    # the [sweep] table as a dict: a grid over the MCP stiffness
    grid = {
        "method": "grid",
        "outputs": ["peak_q1", "final_q1"],
        "parameters": [{"path": "finger.stiffness[0]", "values": np.array([0.005, 0.01, 0.02])}],
    }
    runs = tcpfinger.sweep(cfg, grid)
    assert np.array_equal(runs["finger.stiffness[0]"], [0.005, 0.01, 0.02])
    # the stiffer the MCP spring, the less it flexes
    assert np.all(np.diff(np.abs(runs["peak_q1"] - runs["final_q1"])) != 0)
    with pytest.raises(tcpfinger.InputError,
                       match=r"^seed: does not apply to sweep.method = \"grid\""):
        tcpfinger.sweep(cfg, grid, seed=1)
    with pytest.raises(tcpfinger.InputError, match=r"sweep\.bogus"):
        tcpfinger.sweep(cfg, {**grid, "bogus": 1})


def test_sweep_error_same_message_as_cli(cli, tmp_path):
    # a bad key of the [sweep] table: read (and refused) with the config, as the CLI reads it
    text = (EXAMPLES / "sweep.toml").read_text().replace('method = "lhs"', 'method = "sobol"')
    (tmp_path / "bad.toml").write_text(text)
    p = cli("sweep", "bad.toml", cwd=tmp_path, check=False)
    assert p.returncode == 2
    with pytest.raises(tcpfinger.InputError) as e:
        tcpfinger.parse(text, source="bad.toml")
    assert "error: " + str(e.value) == p.stderr.strip().splitlines()[-1]
    # a bad output (checked against the model's runs): refused by sweep(), as by the CLI's sweep
    text = (EXAMPLES / "sweep.toml").read_text().replace('"peak_q1"', '"peak_q9"')
    text = text.replace('experiment = "fit/', f'experiment = "{EXAMPLES}/fit/')
    (tmp_path / "bad.toml").write_text(text)
    p = cli("sweep", "bad.toml", cwd=tmp_path, check=False)
    assert p.returncode == 2
    cfg = tcpfinger.parse(text, source="bad.toml")
    with pytest.raises(tcpfinger.InputError) as e:
        tcpfinger.sweep(cfg)
    assert "error: " + str(e.value) == p.stderr.strip().splitlines()[-1]


def test_sensitivity_same_csv_and_json_as_cli(cli, tmp_path):
    cli("sensitivity", EXAMPLES / "sensitivity.toml", "-o", tmp_path / "cli.csv",
        "--json", tmp_path / "cli.json")
    s = tcpfinger.sensitivity(tcpfinger.load(EXAMPLES / "sensitivity.toml"))
    assert s.to_csv() == (tmp_path / "cli.csv").read_text()
    assert s.to_json() == (tmp_path / "cli.json").read_text()
    assert len(s) == 6 * 8 and s.percent == 5.0 and len(s.runs) == 17
    assert s.rank[0] == 1 and s.records()[0]["output"] == s.output[0]
    assert np.isfinite(s.sensitivity).all()



def test_exact_sensitivity_same_csv_as_cli(cli, tmp_path):
    text = (EXAMPLES / "sensitivity.toml").read_text()
    text = text.replace('"fit/measured_1.0W.csv"', '"%s"' % (EXAMPLES / "fit" / "measured_1.0W.csv"))
    text = text.replace("percent = 5.0", 'derivatives = "sensitivities"')
    cfg = tmp_path / "exact.toml"
    cfg.write_text(text)
    cli("sensitivity", cfg, "-o", tmp_path / "cli.csv")
    s = tcpfinger.sensitivity(tcpfinger.load(cfg))
    assert s.percent == 0
    assert len(s.runs) == 0
    assert s.to_csv() == (tmp_path / "cli.csv").read_text()
    assert np.isfinite(s.dy_dp).all()

def test_fit_same_numbers_as_cli(cli, tmp_path):
    config = EXAMPLES / "fit" / "fit_power.toml"
    cli("fit", config, "-o", tmp_path / "cli.toml", "--report", tmp_path / "cli.json",
        "--residuals", tmp_path / "cli_res.csv", "-q")
    iterations = []
    res = tcpfinger.fit(tcpfinger.load(config), callback=iterations.append)
    report = json.loads((tmp_path / "cli.json").read_text())
    assert res.names == [p["name"] for p in report["parameters"]]
    assert list(res.values) == [p["value"] for p in report["parameters"]]
    assert list(res.standard_errors) == [p["standard_error"] for p in report["parameters"]]
    assert res.final_cost == report["cost"]["final"] and res.iterations == report["iterations"]
    assert res.covariance.tolist() == report["covariance"]
    assert res.residuals_csv() == (tmp_path / "cli_res.csv").read_text()
    res.write(output=tmp_path / "py.toml", residuals=tmp_path / "py_res.csv")
    assert body(tmp_path / "py.toml") == body(tmp_path / "cli.toml")
    assert (tmp_path / "py_res.csv").read_bytes() == (tmp_path / "cli_res.csv").read_bytes()
    assert res.converged and iterations and iterations[0]["iteration"] == 0
    np.testing.assert_allclose(res.values, [0.01, 0.006, 0.004, 0.016, 0.02], rtol=1e-8)
    # the fitted config simulates the first experiment as the CLI's fitted.toml does
    cli("simulate", tmp_path / "cli.toml", "-o", tmp_path / "fitted.csv")
    assert tcpfinger.simulate(res.fitted).to_csv() == (tmp_path / "fitted.csv").read_text()
    e = res.experiments[0]
    assert e["name"] == "measured_0.5W" and e["signals"]["q1"]["unit"] == "deg"
    q1 = e["signals"]["q1"]
    assert q1["measured"].shape == e["t"].shape == q1["simulated"].shape


def test_fit_of_a_changed_config_with_a_dict_table(cli, tmp_path):
    config = EXAMPLES / "fit" / "fit_power.toml"
    # --set, and a config changed otherwise (the model then comes from Config.to_toml)
    cli("fit", config, "--set", "muscle.pretension=0.55", "--report", tmp_path / "cli.json", "-q")
    report = json.loads((tmp_path / "cli.json").read_text())
    cfg = tcpfinger.load(config).set("muscle.pretension", 0.55)
    assert list(tcpfinger.fit(cfg).values) == [p["value"] for p in report["parameters"]]
    cfg.solver = "rosenbrock"  # the same solver (the default), but a change set() cannot describe
    assert list(tcpfinger.fit(cfg).values) == [p["value"] for p in report["parameters"]]
    # a [fit] table of our own: kt1 alone, from the 1 W experiment, relative to the config's folder
    table = {
        "parameters": [{"name": "finger.stiffness[0]", "start": 0.007, "min": 1e-4, "max": 0.1}],
        "experiment": [{
            "file": "measured_1.0W.csv", "signals": ["q1"], "angle_unit": "deg",
            "input": {"quantity": "power", "type": "step", "value": 1.0, "t0": 0.0, "t1": 2.0},
        }],
        "starts": 1,
    }
    one = tcpfinger.fit(tcpfinger.load(config), table, threads=1)
    assert one.names == ["finger.stiffness[0]"] and one.converged
    with pytest.raises(tcpfinger.InputError, match=r"fit_power\.toml: fit\.parameters\[0\]"):
        no_bounds = {**table, "parameters": [{"name": "finger.stiffness[0]"}]}
        tcpfinger.fit(tcpfinger.load(config), no_bounds)
    with pytest.raises(tcpfinger.InputError, match=r"^starts 0: expected 1 to 10000$"):
        tcpfinger.fit(tcpfinger.load(config), table, starts=0)


def test_fit_callback_exception_is_raised():
    def stop(_):
        raise KeyboardInterrupt("enough")

    with pytest.raises(KeyboardInterrupt, match="enough"):
        cfg = tcpfinger.load(EXAMPLES / "fit" / "fit_power.toml")
        tcpfinger.fit(cfg, callback=stop, threads=2)


def test_analysis_tables_are_the_configs_structs(cli, tmp_path):
    # the [sweep] table is read with the config: set() reaches its numbers as --set does, and a
    # change of the model (set_input) keeps it
    cfg = tcpfinger.load(EXAMPLES / "sweep.toml").set({"sweep.samples": 4,
                                                       "sweep.parameters[0].max": 0.01})
    assert cfg.get("sweep.samples") == 4
    cli("sweep", EXAMPLES / "sweep.toml", "--set", "sweep.samples=4",
        "--set", "sweep.parameters[0].max=0.01", "-o", tmp_path / "cli.csv")
    assert tcpfinger.sweep(cfg).to_csv() == (tmp_path / "cli.csv").read_text()
    with pytest.raises(tcpfinger.InputError, match=r"sweep\.samples: expected a number of runs"):
        cfg.copy().set("sweep.samples", 0)
    changed = cfg.copy().set_input(t=[0.0, 2.0, 2.01, 4.0], u=[1.0, 1.0, 0.0, 0.0])
    assert len(tcpfinger.sweep(changed)) == 4
    # a pickled config keeps its tables
    import pickle
    again = pickle.loads(pickle.dumps(cfg))
    assert tcpfinger.sweep(again).to_csv() == (tmp_path / "cli.csv").read_text()
    # the [fit] table too: set() of fit.max_iterations as `fit --set`
    fit_cfg = tcpfinger.load(EXAMPLES / "fit" / "fit_power.toml").set("fit.max_iterations", 1)
    assert fit_cfg.get("fit.max_iterations") == 1
    cli("fit", EXAMPLES / "fit" / "fit_power.toml", "--set", "fit.max_iterations=1", "-q",
        "--report", tmp_path / "fit.json")
    report = json.loads((tmp_path / "fit.json").read_text())
    assert list(tcpfinger.fit(fit_cfg).values) == [p["value"] for p in report["parameters"]]
