"""tcpfinger.Simulator: stepping a run with an input computed in Python."""

import json

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES


def constant_power_config(solver):
    return tcpfinger.Config({
        "initial": {"equilibrium": True},
        "input": {"quantity": "power", "type": "constant", "value": 0.8},
        "simulation": {"duration": 1.0, "output_dt": 0.01, "solver": solver, "step": 1e-4},
    }, name="constant")


def test_rk4_steps_reproduce_simulate_to_rounding():
    # rk4 splits every output interval into equal steps in both; only the interval lengths
    # differ by rounding (0.03 - 0.02 in simulate, 0.01 in a step)
    cfg = constant_power_config("rk4")
    res = tcpfinger.simulate(cfg)
    # at step = 1e-4 s rk4 is accurate here (at 1e-3 s its run diverged: q1 to 13.5 rad)
    exact = tcpfinger.simulate(constant_power_config("rosenbrock").set(
        {"simulation.rtol": 1e-12, "simulation.atol": 1e-14}))
    assert abs(res.q1[-1] - exact.q1[-1]) < 1e-9
    sim = tcpfinger.Simulator(cfg)
    assert sim.columns == res.columns and sim.t == 0.0
    assert np.array_equal(sim.q, [res.q1[0], res.q2[0], res.q3[0]])
    for k in range(1, 101):
        out = sim.step(0.8, 0.01)
        for name in ("q1", "q2", "q3", "dq1", "T", "F", "E_elec"):
            assert out[name] == pytest.approx(res[name][k], rel=1e-11, abs=1e-15), (k, name)
    assert sim.t == pytest.approx(1.0)
    sim.reset()
    assert sim.t == 0.0 and np.array_equal(sim.q, [res.q1[0], res.q2[0], res.q3[0]])


@pytest.mark.parametrize("solver", ["rk45", "bdf", "rosenbrock"])
def test_adaptive_steps_agree_with_simulate(solver):
    cfg = constant_power_config(solver)
    res = tcpfinger.simulate(cfg)
    sim = tcpfinger.Simulator(cfg)
    out = [sim.step(0.8, 0.01) for _ in range(100)]
    q1 = np.array([o["q1"] for o in out])
    np.testing.assert_allclose(q1, res.q1[1:], rtol=0, atol=1e-6)


def test_closed_loop_controller_reaches_its_target():
    cfg = tcpfinger.load(EXAMPLES / "power_1.0W.toml")
    sim = tcpfinger.Simulator(cfg)
    q_ref = sim.q[0] + 0.3  # flex the MCP joint by 0.3 rad
    dt = 0.02
    integral = 0.0
    for _ in range(int(10.0 / dt)):
        error = q_ref - sim.q[0]
        integral += error * dt
        power = min(max(8.0 * error + 2.0 * integral, 0.0), 2.0)  # W, PI with saturation
        out = sim.step(power, dt)
    assert out["q1"] == pytest.approx(q_ref, abs=0.01)
    assert out["t"] == pytest.approx(10.0) and out["T"] > 25.0


def test_step_errors():
    cfg = tcpfinger.load(EXAMPLES / "power_1.0W.toml")
    sim = tcpfinger.Simulator(cfg)
    with pytest.raises(tcpfinger.InputError,
                       match=r"^.*power_1\.0W\.toml \(Simulator\.step\): input\.value: "
                             r"expected a power profile >= 0 W"):
        sim.step(-1.0, 0.01)
    with pytest.raises(tcpfinger.InputError,
                       match=r"\(Simulator\.step\): dt = 0: expected a step > 0 s$"):
        sim.step(1.0, 0.0)
    with pytest.raises(tcpfinger.InputError,
                       match=r"u = nan: expected a finite input value \(W\)$"):
        sim.step(float("nan"), 0.01)
    assert sim.t == 0.0  # nothing happened
    delayed = tcpfinger.Config({
        "muscle": {"model": "transfer_function", "dead_time": 0.1},
        "input": {"quantity": "power", "type": "constant", "value": 1.0},
        "simulation": {"duration": 1.0},
    })
    with pytest.raises(tcpfinger.InputError, match=r"muscle\.dead_time = 0\.1 s: Simulator\.step"):
        tcpfinger.Simulator(delayed)


def test_temperature_limit_warns_once_and_stop_raises():
    cfg = tcpfinger.load(EXAMPLES / "power_1.5W.toml").set("muscle.max_temperature", 30.0)
    sim = tcpfinger.Simulator(cfg)
    with pytest.warns(tcpfinger.SimulationWarning) as caught:
        for _ in range(100):
            sim.step(1.5, 0.05)
    assert len(caught) == 1 and "crossed muscle.max_temperature" in str(caught[0].message)
    text = (EXAMPLES / "power_1.5W.toml").read_text().replace(
        "max_temperature = 150.0", "max_temperature = 30.0\nstop_at_max_temperature = true")
    stop = tcpfinger.parse(text, source="stop.toml")
    sim = tcpfinger.Simulator(stop)
    with pytest.raises(tcpfinger.SimulationError,
                       match=r"^stop\.toml: run stopped: muscle temperature crossed "
                             r"muscle\.max_temperature = 30 deg C at t = .* s "
                             r"\(of the step from t = .* s\)$"):
        with pytest.warns(tcpfinger.SimulationWarning):
            for _ in range(100):
                sim.step(1.5, 0.05)


# Two actuators (a flexor and an extensor, as examples/antagonist_pair.toml) with constant
# inputs, rk4 on a binary time grid (dt = 1/64 s, step = 1/16384 s): every output interval of
# the command line's run and every step here is the same 256 rk4 steps from the same state, so
# the two agree bit for bit
PAIR = """
[finger]
model = "full"
[initial]
equilibrium = true
[[actuator]]
name = "flexor"
offset = 0.0045
[actuator.input]
quantity = "power"
type = "{flexor_type}"
value = 1.0
{flexor_times}
[actuator.muscle]
model = "thermal"
pretension = 0.5
[[actuator]]
name = "extensor"
moment_arms = [-0.003, -0.003, -0.003]
[actuator.input]
quantity = "power"
type = "{extensor_type}"
value = {extensor_value}
{extensor_times}
[actuator.muscle]
model = "thermal"
pretension = 0.5
[simulation]
duration = 1.0
output_dt = 0.015625
solver = "rk4"
step = 0.00006103515625
"""
DT = 0.015625


def pair_text(switched):
    if switched:  # the flexor on for 0.5 s, then the extensor
        return PAIR.format(flexor_type="step", flexor_times="t0 = 0.0\nt1 = 0.5",
                           extensor_type="step", extensor_value=1.0,
                           extensor_times="t0 = 0.5\nt1 = 2.0")
    return PAIR.format(flexor_type="constant", flexor_times="", extensor_type="constant",
                       extensor_value=0.25, extensor_times="")


def cli_rows(cli, tmp_path, text):
    (tmp_path / "pair.toml").write_text(text)
    cli("simulate", tmp_path / "pair.toml", "-o", tmp_path / "cli.csv")
    lines = (tmp_path / "cli.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [[float(x) for x in line.split(",")] for line in lines[1:]]
    return header, rows


def test_two_actuators_simulate_and_step_bit_for_bit_with_cli(cli, tmp_path):
    header, rows = cli_rows(cli, tmp_path, pair_text(False))
    cfg = tcpfinger.load(tmp_path / "pair.toml")
    # simulate: the command line's CSV, byte for byte
    res = tcpfinger.simulate(cfg)
    assert res.to_csv() == (tmp_path / "cli.csv").read_text()
    assert "F_flexor" in header and "T_extensor" in header
    sim = tcpfinger.Simulator(cfg)
    by_name = tcpfinger.Simulator(cfg)
    assert sim.actuators == ["flexor", "extensor"] and sim.columns == header
    assert len(rows) == 65
    assert np.array_equal(sim.q, rows[0][1:4])
    for k in range(1, len(rows)):
        out = sim.step([1.0, 0.25], DT)
        assert by_name.step({"extensor": 0.25, "flexor": 1.0}, DT) == out
        assert list(out) == header
        for j, name in enumerate(header):
            assert out[name] == rows[k][j], (k, name, out[name], rows[k][j])
    assert sim.t == 1.0
    # and the rk4 run is accurate: rosenbrock at rtol 1e-12 ends at the same angles
    cfg.solver = "rosenbrock"
    tight = tcpfinger.simulate(cfg.set({"simulation.rtol": 1e-12, "simulation.atol": 1e-14}))
    assert np.allclose([tight.q1[-1], tight.q2[-1], tight.q3[-1]], rows[-1][1:4], rtol=0, atol=1e-9)
    # a NumPy array is a sequence of values too; reset starts again
    sim.reset()
    assert sim.step(np.array([1.0, 0.25]), DT)["q1"] == rows[1][header.index("q1")]


def test_two_actuators_switched_inputs_step_as_cli(cli, tmp_path):
    # the CLI's step profiles switch the flexor off and the extensor on at 0.5 s, a step's end:
    # every state column agrees bit for bit; at the switch (and the last row) the CLI's row shows
    # the input that starts there, the step's the one held up to it
    header, rows = cli_rows(cli, tmp_path, pair_text(True))
    sim = tcpfinger.Simulator(tcpfinger.load(tmp_path / "pair.toml"))
    held = {"P_flexor", "P_extensor"}
    assert held <= set(header)
    differ = set()
    for k in range(1, len(rows)):
        out = sim.step([1.0, 0.0] if k <= 32 else [0.0, 1.0], DT)
        for j, name in enumerate(header):
            if out[name] != rows[k][j]:
                differ.add(name)
                assert k in (32, 64) and name in held, (k, name, out[name], rows[k][j])
    assert differ  # the rows at the switch differ in the input, as they should
    q1 = header.index("q1")
    peak = max(r[q1] for r in rows)  # flexed by the flexor's heat, then pulled back
    assert peak > rows[0][q1] + 0.02 and rows[-1][q1] < peak - 0.015


def test_two_actuators_step_errors():
    cfg = tcpfinger.parse(pair_text(False), source="pair.toml")
    sim = tcpfinger.Simulator(cfg)
    with pytest.raises(tcpfinger.InputError,
                       match=r"^pair\.toml \(Simulator\.step\): u: the config has 2 actuators "
                             r"\(flexor, extensor\): expected a sequence of 2 input values"):
        sim.step(1.0, DT)
    with pytest.raises(tcpfinger.InputError,
                       match=r"u: expected 2 input values \(one per actuator\), got 1$"):
        sim.step([1.0], DT)
    with pytest.raises(tcpfinger.InputError,
                       match=r"\(Simulator\.step\): actuator\[1\]\.input\.value: expected a "
                             r"power profile >= 0 W"):
        sim.step([1.0, -0.5], DT)
    with pytest.raises(tcpfinger.InputError,
                       match=r"u\[1\] = nan: expected a finite input value \(W\) of actuator "
                             r"'extensor'$"):
        sim.step([1.0, float("nan")], DT)
    with pytest.raises(tcpfinger.InputError, match=r"u: no value for actuator 'extensor'"):
        sim.step({"flexor": 1.0}, DT)
    with pytest.raises(tcpfinger.InputError, match=r"u: no actuator named 'thumb'"):
        sim.step({"flexor": 1.0, "extensor": 0.0, "thumb": 1.0}, DT)
    assert sim.t == 0.0  # nothing happened


def test_two_actuators_fit_and_sweep_as_cli(cli, tmp_path):
    # the extensor's heat loss, fitted from its own temperature and force (F_extensor,
    # T_extensor) and swept on a grid: Python gives the command line's numbers exactly
    text = pair_text(True).replace('duration = 1.0', 'duration = 2.0')
    (tmp_path / "truth.toml").write_text(text)
    cli("simulate", tmp_path / "truth.toml", "-o", tmp_path / "sim.csv")
    truth = tcpfinger.load(tmp_path / "truth.toml").get("actuator[1].muscle.heat_loss")
    fit = text + (
        "[fit]\nparameters = [ { name = \"actuator[1].muscle.heat_loss\", start = %r, "
        "min = 1e-3, max = 0.1 } ]\n"
        "[[fit.experiment]]\nfile = \"sim.csv\"\nsignals = [\"q1\", \"T_extensor\", \"F_extensor\"]\n"
        % (1.25 * truth))
    (tmp_path / "fit.toml").write_text(fit)
    cli("fit", "fit.toml", "--report", "cli.json", "-q", cwd=tmp_path)
    report = json.loads((tmp_path / "cli.json").read_text())
    res = tcpfinger.fit(tcpfinger.load(tmp_path / "fit.toml"))
    assert res.names == ["actuator[1].muscle.heat_loss"]
    assert list(res.values) == [p["value"] for p in report["parameters"]]
    assert res.final_cost == report["cost"]["final"]
    assert res.values[0] == pytest.approx(truth, rel=1e-5)
    sweep = text + (
        "[sweep]\nmethod = \"grid\"\noutputs = [\"peak_q1\", \"final_q1\"]\n"
        "[[sweep.parameters]]\npath = \"actuator[1].muscle.heat_loss\"\n"
        "values = [%r, %r, %r]\n" % (0.5 * truth, truth, 2 * truth))
    (tmp_path / "sweep.toml").write_text(sweep)
    cli("sweep", tmp_path / "sweep.toml", "-o", tmp_path / "cli_sweep.csv")
    runs = tcpfinger.sweep(tcpfinger.load(tmp_path / "sweep.toml"))
    assert runs.to_csv() == (tmp_path / "cli_sweep.csv").read_text()
    # the more heat the extensor loses, the less it pulls back: final_q1 rises with it
    assert np.all(np.diff(runs["final_q1"]) > 0)
