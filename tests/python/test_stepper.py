"""tcpfinger.Simulator: stepping a run with an input computed in Python."""

import time

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES


def constant_power_config(solver):
    return tcpfinger.Config({
        "initial": {"equilibrium": True},
        "input": {"quantity": "power", "type": "constant", "value": 0.8},
        "simulation": {"duration": 1.0, "output_dt": 0.01, "solver": solver, "step": 1e-3},
    }, name="constant")


def test_rk4_steps_reproduce_simulate_to_rounding():
    # rk4 splits every output interval into equal steps in both; only the interval lengths
    # differ by rounding (0.03 - 0.02 in simulate, 0.01 in a step)
    cfg = constant_power_config("rk4")
    res = tcpfinger.simulate(cfg)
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


def test_cost_per_step():
    # not a limit: the figure docs/python.md quotes (printed with pytest -s)
    for solver in ("rk45", "rk4", "bdf", "rosenbrock"):
        sim = tcpfinger.Simulator(constant_power_config(solver))
        n = 200
        start = time.perf_counter()
        for _ in range(n):
            sim.step(0.8, 0.01)
        per_step = (time.perf_counter() - start) / n
        print(f"Simulator.step, {solver}, dt = 0.01 s: {per_step * 1e6:.0f} us per step")
        assert per_step < 0.5
