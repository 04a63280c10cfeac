"""A NumPy-array input profile (Config.set_input): a `table` profile, checked like a config."""

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES

BASE = EXAMPLES / "power_1.0W.toml"


def table_config(tmp_path, t, u, quantity):
    # the same profile written in a config file: [input] type = "table"
    text = BASE.read_text()
    start = text.index("[input]")
    end = text.index("[", start + 1)
    points = ", ".join(f"[{float(a)!r}, {float(b)!r}]" for a, b in zip(t, u))
    table = f'[input]\nquantity = "{quantity}"\ntype = "table"\npoints = [{points}]\n\n'
    text = text[:start] + table + text[end:]
    path = tmp_path / "table.toml"
    path.write_text(text)
    return path


def test_numpy_profile_same_as_a_table_in_a_file(cli, tmp_path):
    t = np.linspace(0.0, 10.0, 41)
    u = 0.8 * (1.0 - np.cos(np.pi * t / 5.0)) / 2.0  # a smooth power ramp up and down, W
    cfg = tcpfinger.load(BASE).set_input(t=t, u=u, quantity="power")
    assert cfg.quantity == "power"
    cli("simulate", table_config(tmp_path, t, u, "power"), "-o", tmp_path / "cli.csv")
    assert tcpfinger.simulate(cfg).to_csv() == (tmp_path / "cli.csv").read_text()


def test_force_profile_on_a_thermal_config_drops_the_muscle():
    cfg = tcpfinger.load(BASE).set_input(t=[0.0, 1.0], u=[0.0, 1.0], quantity="force")
    res = tcpfinger.simulate(cfg.set("simulation.duration", 1.0))
    assert "T" not in res and res["F"][-1] == pytest.approx(1.0)
    # and back: an electric input gets the default thermal muscle, as in a file
    back = cfg.copy().set_input(t=[0.0, 1.0], u=[1.0, 1.0], quantity="power")
    assert "T" in tcpfinger.simulate(back)


@pytest.mark.parametrize("t, u, quantity, message", [
    ([0.0, 1.0], [0.0, -1.0], "power",
     r"^.*power_1\.0W\.toml \(after set_input\): input\.points: expected a power profile >= 0 W"),
    ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], None, r"\(after set_input\): input\.points\[2\]"),
    ([0.0, 1.0], [0.0], None, r"input\.points: t has 2 values and u has 1"),
    ([[0.0, 1.0]], [[0.0, 1.0]], None, r"t: expected a 1-D array, got 2 dimensions"),
    ([0.0, 1.0], [0.0, 1.0], "torque",
     r'input\.quantity: expected "force" \| "power" \| .*, got "torque"'),
    ([0.0, np.nan], [0.0, 1.0], None, r"\(after set_input\): input\.points\[1\]"),
])
def test_bad_profiles(t, u, quantity, message):
    cfg = tcpfinger.load(BASE)
    before = cfg.to_toml()
    with pytest.raises(tcpfinger.InputError, match=message):
        cfg.set_input(t=t, u=u, quantity=quantity)
    assert cfg.to_toml() == before
