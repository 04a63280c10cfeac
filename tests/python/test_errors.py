"""Errors are Python exceptions whose message is the command line's one error line."""

import math
import warnings

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES, error_line

GOOD = """
[input]
type = "constant"
value = 0.5
[simulation]
duration = 0.5
output_dt = 0.01
"""


def write(tmp_path, text, name="c.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def cli_error(cli, *args, cwd, code=2):
    p = cli(*args, cwd=cwd, check=False)
    assert p.returncode == code, p.stderr
    return error_line(p.stderr)


def test_exception_classes():
    assert issubclass(tcpfinger.InputError, tcpfinger.Error)
    assert issubclass(tcpfinger.InputError, ValueError)
    assert issubclass(tcpfinger.SimulationError, tcpfinger.Error)
    assert issubclass(tcpfinger.SimulationError, RuntimeError)
    assert issubclass(tcpfinger.NoEffectWarning, UserWarning)
    assert issubclass(tcpfinger.SimulationWarning, RuntimeWarning)


@pytest.mark.parametrize("text", [
    GOOD.replace("value = 0.5", "value = -1.0"),                        # a force profile < 0
    GOOD + "[finger]\nmasses = [0.006, -0.003, 0.002]\n",               # a negative mass
    GOOD + "[finger]\nmasess = [0.006, 0.003, 0.002]\n",                # an unknown key
    GOOD.replace("duration = 0.5", "duration = \"long\""),              # a wrong type
    GOOD.replace("[simulation]", "[simulation\n"),                      # a TOML syntax error
    GOOD.replace('type = "constant"\nvalue = 0.5',
                 'type = "csv"\nfile = "none.csv"\nvalue_column = "F"'),    # a missing CSV file
])
def test_bad_config_file(text, cli, tmp_path, monkeypatch):
    write(tmp_path, text)
    expected = cli_error(cli, "simulate", "c.toml", cwd=tmp_path)
    monkeypatch.chdir(tmp_path)  # the same relative path in both messages
    with pytest.raises(tcpfinger.InputError) as e:
        tcpfinger.load("c.toml")
    assert str(e.value) == expected


def test_missing_file(cli, tmp_path):
    expected = cli_error(cli, "simulate", tmp_path / "missing.toml", cwd=tmp_path)
    with pytest.raises(tcpfinger.InputError) as e:
        tcpfinger.load(tmp_path / "missing.toml")
    assert str(e.value) == expected


@pytest.mark.parametrize("setting", [
    ("finger.nonsense", 1.0),
    ("finger.masses[1]", -1.0),
    ("finger.masses[3]", 1.0),
    ("finger.masses[x]", 1.0),
    ("simulation.output_dt", 10.0),
    ("input.value", -2.0),
])
def test_bad_set_same_message_as_cli_set(setting, cli, tmp_path):
    path, value = setting
    config = write(tmp_path, GOOD)
    expected = cli_error(cli, "simulate", config, "--set", f"{path}={value!r}", cwd=tmp_path)
    cfg = tcpfinger.load(config)
    before = cfg.to_toml()
    with pytest.raises(tcpfinger.InputError) as e:
        cfg.set(path, value)
    assert str(e.value) == expected
    assert cfg.to_toml() == before  # unchanged


def test_set_without_effect_warns(tmp_path):
    cfg = tcpfinger.load(write(tmp_path, GOOD))
    with pytest.warns(tcpfinger.NoEffectWarning,
                      match="muscle.heat_loss = 0.1 has no effect: the config has no"):
        cfg.set("muscle.heat_loss", 0.1)


def test_simulation_error_same_message_as_cli(cli, tmp_path):
    text = GOOD.replace("output_dt = 0.01", "output_dt = 0.5\nmax_steps = 100")
    config = write(tmp_path, text.replace("value = 0.5", "value = 5.0"))
    expected = cli_error(cli, "simulate", config, cwd=tmp_path, code=3)
    with pytest.raises(tcpfinger.SimulationError) as e:
        tcpfinger.simulate(tcpfinger.load(config))
    assert str(e.value) == expected
    assert expected.startswith("simulation stopped: t = ")


def test_temperature_stop_is_a_warning_with_the_cli_line(cli, tmp_path):
    text = (EXAMPLES / "power_1.5W.toml").read_text().replace(
        "max_temperature = 150.0", "max_temperature = 40.0\nstop_at_max_temperature = true")
    config = write(tmp_path, text)
    expected = cli_error(cli, "simulate", config, "-o", "cli.csv", cwd=tmp_path, code=3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = tcpfinger.simulate(tcpfinger.load(config))
    assert res.stopped_early and res.t[-1] < 20.0
    assert any(str(w.message) == expected and w.category is tcpfinger.SimulationWarning
               for w in caught)
    assert res.to_csv() == (tmp_path / "cli.csv").read_text()


def test_dict_config_errors():
    with pytest.raises(tcpfinger.InputError,
                       match=r"^<dict>: input: missing required key: expected an \[input\] table"):
        tcpfinger.Config({"simulation": {"duration": 1.0}})
    with pytest.raises(tcpfinger.InputError,
                       match=r"^<dict>: finger\.masses\[1\]: expected a positive mass in kg, "
                             r"got -1$"):
        tcpfinger.Config({"input": {"type": "constant", "value": 0.0},
                          "simulation": {"duration": 1.0},
                          "finger": {"masses": [0.006, -1, 0.002]}})
    with pytest.raises(tcpfinger.InputError,
                       match=r"^mine: finger.masses\[0\]: None is not a config value$"):
        tcpfinger.Config({"finger": {"masses": [None, 1, 2]}}, name="mine")
    with pytest.raises(tcpfinger.InputError, match="expected a dict of tables"):
        tcpfinger.Config([1, 2])


def test_choices():
    cfg = tcpfinger.Config({"input": {"type": "constant", "value": 0.0},
                            "simulation": {"duration": 1.0}})
    with pytest.raises(tcpfinger.InputError,
                       match=r'^--solver: expected "rk45" \| "rk4" \| "bdf" \| "rosenbrock", got "euler"$'):
        cfg.solver = "euler"
    with pytest.raises(tcpfinger.InputError,
                       match=r'^--model: expected "full" \| "paper", got "x"$'):
        cfg.model = "x"
    assert cfg.solver == "rosenbrock"  # the default, unchanged by the refused value


def test_dynamics_argument_errors():
    cfg = tcpfinger.load(EXAMPLES / "reference_finger_fis.toml")
    with pytest.raises(tcpfinger.InputError,
                       match=r"^dynamics: q: expected shape \(3,\) or \(N, 3\), got \(4,\)$"):
        tcpfinger.dynamics(cfg, np.zeros(4), np.zeros(3), np.zeros(3))
    with pytest.raises(tcpfinger.InputError, match="different N: 2 and 5"):
        tcpfinger.dynamics(cfg, np.zeros((2, 3)), np.zeros((5, 3)), np.zeros(3))
    assert not math.isnan(tcpfinger.dynamics(cfg, [0, 0, 0], [0, 0, 0], [0, 0, 0])[0])
