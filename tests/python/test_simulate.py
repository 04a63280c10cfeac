"""simulate() gives the command line's numbers, bit for bit, for every example config."""

import copy
import hashlib
import pickle
import threading
import time

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES, body, example_configs


@pytest.mark.parametrize("config", example_configs(), ids=lambda p: p.name)
def test_every_example_same_csv_and_record_as_cli(config, cli, tmp_path):
    cli("simulate", config, "-o", tmp_path / "cli.csv")
    res = tcpfinger.simulate(tcpfinger.load(config))
    res.to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert body(tmp_path / "py.config.toml") == body(tmp_path / "cli.config.toml")
    # both records hold the CSV's SHA-256 (docs/output.md): hashlib's of the bytes on disk
    digest = hashlib.sha256((tmp_path / "py.csv").read_bytes()).hexdigest()
    for record in ("py.config.toml", "cli.config.toml"):
        assert f"# csv_sha256 = {digest}\n" in (tmp_path / record).read_text()
    # the columns are the CSV's numbers exactly (shortest round-trip text)
    lines = (tmp_path / "cli.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert res.columns == header
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    for j, name in enumerate(header):
        assert np.array_equal(res[name], rows[:, j]), name
    assert res.to_csv() == (tmp_path / "cli.csv").read_text()


def test_columns_by_name_and_attribute():
    res = tcpfinger.simulate(tcpfinger.load(EXAMPLES / "power_1.0W.toml"))
    assert res.t is not None and np.array_equal(res.t, res["t"])
    assert np.array_equal(res.q1, res["q1"])
    assert "T" in res and "nonsense" not in res
    assert len(res) == res["t"].size
    assert res.units["q1"] == "rad" and res.units["T"] == "deg C"
    assert res.to_numpy().shape == (len(res), len(res.columns))
    assert list(res) == res.columns == res.keys()
    assert list(dict(res)) == res.columns and np.array_equal(dict(res)["T"], res.T)
    with pytest.raises(ValueError):
        res["q1"][0] = 1.0  # read-only views of the result
    with pytest.raises(KeyError, match="'nonsense': no such column"):
        res["nonsense"]
    with pytest.raises(AttributeError):
        res.nonsense
    assert res.stats.steps > 0 and res.stats.segments >= 1
    assert "[simulation]" in res.run_record and res.config.source.endswith("power_1.0W.toml")


def test_set_same_as_cli_set(cli, tmp_path):
    config = EXAMPLES / "reference_finger_fis.toml"
    cli("simulate", config, "--set", "finger.stiffness[0]=0.02", "--set", "finger.damping=4e-4",
        "-o", tmp_path / "cli.csv")
    cfg = tcpfinger.load(config).set("finger.stiffness[0]", 0.02).set({"finger.damping": 4e-4})
    assert cfg.get("finger.stiffness[0]") == 0.02 and cfg.get("finger.damping[2]") == 4e-4
    tcpfinger.simulate(cfg).to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    assert body(tmp_path / "py.config.toml") == body(tmp_path / "cli.config.toml")


def test_model_and_solver_same_as_cli(cli, tmp_path):
    config = EXAMPLES / "power_0.5W.toml"
    cli("simulate", config, "--model", "paper", "--solver", "bdf", "-o", tmp_path / "cli.csv")
    cfg = tcpfinger.load(config)
    cfg.model = "paper"
    cfg.solver = "bdf"
    assert (cfg.model, cfg.solver, cfg.quantity) == ("paper", "bdf", "power")
    assert tcpfinger.simulate(cfg).to_csv() == (tmp_path / "cli.csv").read_text()


def test_set_takes_choices_and_flags_as_cli_set(cli, tmp_path):
    config = EXAMPLES / "power_0.5W.toml"
    cli("simulate", config, "--set", "simulation.solver=bdf", "-o", tmp_path / "cli.csv")
    cfg = tcpfinger.load(config).set("simulation.solver", "bdf")
    assert cfg.solver == "bdf"
    assert tcpfinger.simulate(cfg).to_csv() == (tmp_path / "cli.csv").read_text()
    with pytest.raises(tcpfinger.InputError, match=r"got 'bdfx' \(did you mean \"bdf\"\?\)"):
        cfg.set("simulation.solver", "bdfx")
    assert cfg.solver == "bdf"  # unchanged
    assert "isometric = true" in cfg.set("simulation.isometric", True).to_toml()


def test_config_from_dict_and_text_and_pickle():
    cfg = tcpfinger.load(EXAMPLES / "power_1.0W.toml")
    expected = tcpfinger.simulate(cfg).to_csv()
    assert tcpfinger.simulate(tcpfinger.Config(cfg.to_dict())).to_csv() == expected
    assert tcpfinger.simulate(tcpfinger.parse(cfg.to_toml())).to_csv() == expected
    assert tcpfinger.simulate(pickle.loads(pickle.dumps(cfg))).to_csv() == expected
    # copies are independent
    other = copy.deepcopy(cfg).set("finger.stiffness[0]", 0.02)
    assert cfg.get("finger.stiffness[0]") != other.get("finger.stiffness[0]")
    # a dict with NumPy values
    d = {
        "finger": {"stiffness": np.array([0.01, 0.006, 0.004])},
        "input": {"type": "constant", "value": np.float64(0.5)},
        "simulation": {"duration": 0.2, "output_dt": 0.01, "solver": "rk45"},
    }
    res = tcpfinger.simulate(tcpfinger.Config(d, name="mine"))
    assert res["t"][-1] == pytest.approx(0.2) and res.config.source == "mine"
    assert "finger.stiffness[0]" in tcpfinger.config_paths()


def test_sampled_at_given_times():
    cfg = tcpfinger.load(EXAMPLES / "power_1.0W.toml")
    res = tcpfinger.simulate(cfg)
    times = np.array([0.0, 0.5, 1.25, 7.0, 19.5])
    sampled = tcpfinger.simulate(cfg, times=times)
    assert np.array_equal(sampled.t, times)
    idx = [int(round(t / 0.001)) for t in times]
    np.testing.assert_allclose(sampled.q1, res.q1[idx], rtol=0, atol=1e-9)


def test_gil_is_released_while_it_runs():
    # a run of about 0.5 s of CPU (2e6 fixed rk4 steps, few output rows): long against the main
    # loop's ticks even when a loaded machine delays each 1 ms sleep by tens of ms (the stress
    # run found the earlier 0.1 s run, most of it output rows, too short: 3 ticks)
    cfg = tcpfinger.load(EXAMPLES / "power_1.0W.toml")
    cfg.solver = "rk4"
    cfg = (cfg.set("simulation.duration", 20.0).set("simulation.step", 1e-5)
           .set("simulation.output_dt", 0.1))
    done = threading.Event()
    worker = threading.Thread(target=lambda: (tcpfinger.simulate(cfg), done.set()))
    ticks = 0
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    # with the GIL held for the whole run the loop could not have gone on
    assert ticks >= 5
