"""The dynamics functions for users who build their own loops."""

import numpy as np
import pytest
import tcpfinger
from conftest import EXAMPLES


@pytest.fixture
def cfg():
    return tcpfinger.load(EXAMPLES / "reference_finger_fis.toml")


def test_mass_matrix_symmetric_positive_definite(cfg):
    rng = np.random.default_rng(1)
    q = rng.uniform(-1.5, 1.5, size=(20, 3))
    d = tcpfinger.mass_matrix(cfg, q)
    assert d.shape == (20, 3, 3)
    assert np.allclose(d, d.transpose(0, 2, 1), rtol=0, atol=0)
    assert np.all(np.linalg.eigvalsh(d) > 0)
    assert np.array_equal(tcpfinger.mass_matrix(cfg, q[3]), d[3])


def test_forward_and_inverse_dynamics_agree(cfg):
    rng = np.random.default_rng(2)
    q, dq, tau = (rng.uniform(-1, 1, size=(10, 3)) for _ in range(3))
    tau *= 1e-3
    ddq = tcpfinger.dynamics(cfg, q, dq, tau)
    assert ddq.shape == (10, 3)
    back = tcpfinger.inverse_dynamics(cfg, q, dq, ddq)
    np.testing.assert_allclose(back, tau, rtol=1e-9, atol=1e-15)
    # D q'' + C q' + phi + c_d q' = tau, from the parts
    d = tcpfinger.mass_matrix(cfg, q)
    rhs = tau - tcpfinger.coriolis_torques(cfg, q, dq) - tcpfinger.potential_gradient(cfg, q) \
        - dq * np.array([5e-4, 3e-4, 2e-4])
    np.testing.assert_allclose(np.einsum("nij,nj->ni", d, ddq), rhs, rtol=1e-9, atol=1e-15)
    # one state broadcast against many torques
    one = tcpfinger.dynamics(cfg, q[0], dq[0], tau)
    assert np.array_equal(one[0], ddq[0])


def test_matches_the_simulated_motion(cfg):
    # at rest with the tendon force F of the run: the acceleration the run starts with (over 1 us)
    short = cfg.copy().set({"simulation.duration": 1e-5, "simulation.output_dt": 1e-6})
    res = tcpfinger.simulate(short)
    q0 = np.array([res.q1[0], res.q2[0], res.q3[0]])
    tau = tcpfinger.tendon_torques(cfg, res.F[0])
    np.testing.assert_allclose(tau, [res.tau1[0], res.tau2[0], res.tau3[0]], rtol=1e-15)
    # dq(t1) - dq(t0) = dt (a(t0) + a(t1)) / 2 + O(dt^3), a = dynamics at each sample
    q = np.column_stack([res.q1, res.q2, res.q3])
    dq = np.column_stack([res.dq1, res.dq2, res.dq3])
    tau = np.column_stack([res.tau1, res.tau2, res.tau3])
    a = tcpfinger.dynamics(cfg, q[:2], dq[:2], tau[:2])
    np.testing.assert_allclose((dq[1] - dq[0]) / res.t[1], (a[0] + a[1]) / 2, rtol=1e-5)
    tip = tcpfinger.joint_positions(cfg, q0)[3]
    assert tip == pytest.approx([res.tip_x[0], res.tip_y[0]], abs=1e-15)
