"""tcpfinger.sobol and tcpfinger.morris on textbook functions with known indices."""

import math

import numpy as np
import pytest
import tcpfinger

A, B = 7.0, 0.1


def ishigami(x):
    return math.sin(x[0]) + A * math.sin(x[1]) ** 2 + B * x[2] ** 4 * math.sin(x[0])


def ishigami_rows(x):
    return np.sin(x[:, 0]) + A * np.sin(x[:, 1]) ** 2 + B * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_exact():
    # V1 = (1 + b pi^4 / 5)^2 / 2, V2 = a^2 / 8, V13 = 8 b^2 pi^8 / 225 (V3 = V12 = V23 = 0)
    v1 = 0.5 * (1 + B * math.pi**4 / 5) ** 2
    v2 = A * A / 8
    v13 = 8 * B * B * math.pi**8 / 225
    v = v1 + v2 + v13
    return np.array([v1, v2, 0]) / v, np.array([v1 + v13, v2, v13]) / v, v13 / v


BOX = {"x1": (-math.pi, math.pi), "x2": (-math.pi, math.pi), "x3": (-math.pi, math.pi)}


def test_sobol_ishigami_matches_exact_indices_within_intervals():
    s1, st, s13 = ishigami_exact()
    r = tcpfinger.sobol(ishigami, BOX, 2**12, seed=3, second_order=True)
    assert r["names"] == ["x1", "x2", "x3"]
    assert r["evaluations"] == 2**12 * 8
    np.testing.assert_allclose(r["S1"], s1, atol=0.03)
    np.testing.assert_allclose(r["ST"], st, atol=0.03)
    assert np.all(r["S1_low"] <= s1) and np.all(s1 <= r["S1_high"])
    assert np.all(r["ST_low"] <= st) and np.all(st <= r["ST_high"])
    assert r["S2"].shape == (3, 3)
    assert abs(r["S2"][0, 2] - s13) < 0.05 and abs(r["S2"][0, 1]) < 0.05
    assert math.isnan(r["S2"][2, 0])
    assert r["ranking"] == ["x1", "x2", "x3"]


def test_vectorized_and_sample_analyze_give_the_same_numbers():
    one = tcpfinger.sobol(ishigami, BOX, 256, seed=5)
    many = tcpfinger.sobol(ishigami_rows, BOX, 256, seed=5, vectorized=True)
    x = tcpfinger.sobol_sample(BOX, 256, seed=5)
    assert x.shape == (256 * 5, 3)
    split = tcpfinger.sobol_analyze(BOX, 256, ishigami_rows(x), seed=5)
    for key in ("S1", "S1_low", "S1_high", "ST", "ST_low", "ST_high"):
        # the same points: the per-row and the vectorised sines agree to the last bits
        np.testing.assert_allclose(one[key], many[key], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(many[key], split[key])
    assert tcpfinger.sobol(ishigami, BOX, 256, seed=6)["S1"][0] != one["S1"][0]


def test_sobol_g_function_total_indices():
    a = np.array([0, 1, 4.5, 9, 99, 99])
    vi = 1 / (3 * (1 + a) ** 2)
    v = np.prod(1 + vi) - 1
    st = vi * np.prod(1 + vi) / (1 + vi) / v

    def g(x):
        return np.prod((np.abs(4 * x - 2) + a) / (1 + a), axis=1)

    r = tcpfinger.sobol(g, [(0, 1)] * 6, 2**13, seed=1, vectorized=True)
    np.testing.assert_allclose(r["ST"], st, atol=0.02)
    np.testing.assert_allclose(r["S1"], vi / v, atol=0.02)
    assert r["names"] == [f"x{i}" for i in range(1, 7)]


def test_morris_linear_function_exact():
    c = np.array([1.0, -4.0, 0.25])
    box = [(0, 2), (1, 2), (-5, 5)]
    r = tcpfinger.morris(lambda x: float(c @ x), box, 20, seed=2, names=["a", "b", "c"])
    ee = c * np.array([2.0, 1.0, 10.0])
    np.testing.assert_allclose(r["mu"], ee, rtol=1e-12)
    np.testing.assert_allclose(r["mu_star"], abs(ee), rtol=1e-12)
    np.testing.assert_allclose(r["sigma"], 0, atol=1e-11)
    assert r["effects"].shape == (20, 3)
    assert r["ranking"] == ["b", "c", "a"]
    assert r["evaluations"] == 20 * 4
    x = tcpfinger.morris_sample(box, 20, seed=2)
    again = tcpfinger.morris_analyze(box, 20, x @ c, seed=2)
    np.testing.assert_allclose(again["mu"], r["mu"], rtol=1e-12)


@pytest.mark.parametrize(
    "call, kind, text",
    [
        (lambda: tcpfinger.sobol(ishigami, BOX, 100), tcpfinger.InputError,
         "samples 100: expected a power of 2"),
        (lambda: tcpfinger.sobol(ishigami, [(1, 0)], 8), tcpfinger.InputError,
         "sobol: bounds of x1: [1, 0]: expected low < high"),
        (lambda: tcpfinger.sobol(ishigami, None, 8), TypeError, "bounds"),
        (lambda: tcpfinger.sobol(None, BOX, 8), TypeError, "func: expected a function"),
        (lambda: tcpfinger.sobol(lambda x: float("nan"), BOX, 8), tcpfinger.InputError,
         "func's value at run 0: expected a finite number"),
        (lambda: tcpfinger.sobol(lambda x: "a", BOX, 8), TypeError, ""),
        (lambda: tcpfinger.sobol(ishigami_rows, BOX, 8, vectorized=True, bootstrap=-1),
         tcpfinger.InputError, "bootstrap -1"),
        (lambda: tcpfinger.sobol_analyze(BOX, 8, [1.0, 2.0]), tcpfinger.InputError,
         "2 values for a design of 40 runs"),
        (lambda: tcpfinger.morris(ishigami, BOX, 10, levels=3), tcpfinger.InputError,
         "levels 3: expected an even number"),
        (lambda: tcpfinger.morris(ishigami, BOX, 1), tcpfinger.InputError, "trajectories 1"),
        (lambda: tcpfinger.sobol(ishigami, BOX, 8, names=["a"]), tcpfinger.InputError,
         "1 names for 3 parameters"),
    ],
)
def test_bad_arguments_are_named(call, kind, text):
    with pytest.raises(kind, match=None) as e:
        call()
    assert text in str(e.value)


def test_a_function_error_propagates():
    def boom(x):
        raise ZeroDivisionError("in the model")

    with pytest.raises(ZeroDivisionError, match="in the model"):
        tcpfinger.sobol(boom, BOX, 8)
