"""The time integrators against their closed forms: period error, energy, numerical damping."""
import math

import numpy as np
import pytest

from ftcas.analysis.linearize import linearize, undamped_frequencies
from ftcas.discretize.scheme import generalized_alpha, hht, newmark
from helpers import compiled, example, oscillator


def test_chain_eigenfrequencies_match_analytic():
    n, m, k = 8, 0.5, 3.0e3
    inst = compiled(example("spring_chain", n=n, m=m, k=k)).instance()
    f = undamped_frequencies(linearize(inst))
    j = np.arange(1, n + 1)
    analytic = 2 * math.sqrt(k / m) * np.sin(j * math.pi / (2 * (n + 1))) / (2 * math.pi)
    np.testing.assert_allclose(f, analytic, rtol=1e-10)


def _recurrence_cos(x: np.ndarray) -> float:
    """Least-squares cos(omega_num h) from x_{n+1} + x_{n-1} = 2 cos(omega_num h) x_n."""
    lhs = x[2:] + x[:-2]
    return float(lhs @ x[1:-1] / (2 * x[1:-1] @ x[1:-1]))


@pytest.mark.parametrize("beta", [0.25, 1.0 / 6.0])
@pytest.mark.parametrize("omega_h", [0.1, 0.5, 1.0])
def test_newmark_period_error_matches_formula(beta, omega_h):
    scheme = newmark(beta=beta)
    omega = 2 * math.pi
    h = omega_h / omega
    inst = compiled(oscillator(), scheme=scheme).instance()
    inst.reset(x=[1e-2])
    inst.initialize()
    res = inst.simulate(3000, h)
    x = np.concatenate([[1e-2], res.x[:, 0]])
    measured_ratio = omega_h / math.acos(_recurrence_cos(x))
    assert measured_ratio == pytest.approx(scheme.period_ratio(omega_h), rel=1e-9)
    # the textbook small-step form: T_num/T - 1 = (beta - 1/12) (omega h)^2 / 2 + O(h^4), (omega h)^2/12 at beta = 1/4
    assert measured_ratio - 1 == pytest.approx((beta - 1 / 12) * omega_h ** 2 / 2, rel=0.1)


def test_chain_mode_period_error():
    """A pure mode of the chain oscillates with the Newmark-distorted period of its own frequency."""
    n, m, k = 6, 1.0, 1.0e4
    inst = compiled(example("spring_chain", n=n, m=m, k=k)).instance()
    j = 3
    omega = 2 * math.sqrt(k / m) * math.sin(j * math.pi / (2 * (n + 1)))
    shape = np.sin(j * math.pi * np.arange(1, n + 1) / (n + 1)) * 1e-3
    h = 0.8 / omega
    inst.reset(x=shape)
    inst.initialize()
    res = inst.simulate(2000, h)
    modal = res.x @ shape / (shape @ shape)
    x = np.concatenate([[1.0], modal])
    measured = (omega * h) / math.acos(_recurrence_cos(x))
    assert measured == pytest.approx(newmark().period_ratio(omega * h), rel=1e-9)


def test_average_acceleration_conserves_energy():
    inst = compiled(example("spring_chain", n=12, m=0.2, k=5.0e3)).instance()
    rng = np.random.default_rng(1)
    inst.reset(x=rng.normal(scale=1e-3, size=12), v=rng.normal(scale=1e-2, size=12))
    inst.initialize()
    res = inst.simulate(10_000, 2e-3)      # top mode: omega h ~ 0.6
    energy = res.output("kinetic_energy") + res.output("potential_energy")
    assert np.max(np.abs(energy / energy[0] - 1)) < 1e-10


def _amplification_radius(scheme, omega_h: float) -> float:
    """Spectral radius of the scheme's amplification matrix for x'' + omega^2 x = 0 (h = 1).

    Independent of the C code: solves the three scheme relations for (x, v, a)_{n+1}.
    """
    am, af, b, g = scheme.alpha_m, scheme.alpha_f, scheme.beta, scheme.gamma
    w2 = omega_h ** 2
    # unknowns (x1, v1, a1) in terms of (x0, v0, a0):
    # (1-am) a1 + am a0 + w2 ((1-af) x1 + af x0) = 0
    # x1 = x0 + v0 + (1/2 - b) a0 + b a1 ;  v1 = v0 + (1-g) a0 + g a1
    lhs = np.array([[w2 * (1 - af), 0, 1 - am], [1, 0, -b], [0, 1, -g]])
    rhs = np.array([[-w2 * af, 0, -am], [1, 1, 0.5 - b], [0, 1, 1 - g]])
    return float(max(abs(np.linalg.eigvals(np.linalg.solve(lhs, rhs)))))


@pytest.mark.parametrize("scheme", [generalized_alpha(0.6), generalized_alpha(0.0), hht(-0.3)],
                         ids=lambda s: s.name)
@pytest.mark.parametrize("omega_h", [0.05, 1.0, 10.0, 1000.0])
def test_damped_schemes_dissipate_as_designed(scheme, omega_h):
    omega = 2 * math.pi
    h = omega_h / omega
    expected = _amplification_radius(scheme, omega_h)
    inst = compiled(oscillator(), scheme=scheme).instance()
    inst.reset(x=[1e-2])
    inst.initialize()
    # long enough to average the in-period wobble of the discrete energy, short of underflow
    nsteps = 4000 if expected > 0.95 else max(40, min(4000, int(200 / max(-math.log(max(expected, 1e-30)), 1e-9))))
    res = inst.simulate(nsteps, h, record_outputs=True)
    energy = res.output("kinetic_energy") + res.output("potential_energy")
    # energy ~ rho^(2n): the slope of log(energy) over the second half is 2 log(rho)
    half = nsteps // 2
    n = np.arange(half, nsteps)
    rate = math.exp(np.polyfit(n, np.log(energy[half:]), 1)[0] / 2) if expected >= 1e-3 else 0.0
    if omega_h >= 1000:
        rho_inf = {"generalized-alpha(rho_inf=0.6)": 0.6, "generalized-alpha(rho_inf=0)": 0.0}.get(scheme.name)
        if rho_inf is not None:
            assert _amplification_radius(scheme, 1e7) == pytest.approx(rho_inf, abs=1e-4)  # design limit (approached slowly: a repeated root)
    if expected < 1e-3:
        assert energy[-1] / energy[0] < 1e-20
    else:
        # at large omega h the roots nearly coincide and the decay picks up an n^k factor
        assert rate == pytest.approx(expected, rel=2e-3 if omega_h <= 10 else 2e-2)


def test_generalized_alpha_keeps_low_modes():
    """rho_inf = 0.8 damps the well-resolved mode by well under 1 % per period."""
    omega = 2 * math.pi
    h = 0.02 / omega
    inst = compiled(oscillator(), scheme=generalized_alpha(0.8)).instance()
    inst.reset(x=[1e-2])
    inst.initialize()
    steps_per_period = int(round(2 * math.pi / 0.02))
    res = inst.simulate(10 * steps_per_period, h)
    energy = res.output("kinetic_energy") + res.output("potential_energy")
    assert 1 - energy[-1] / energy[0] < 1e-3


def test_predictor_follows_the_stiff_modes_alternation():
    """The step's predictor takes the acceleration of two steps back (ftcas_step.c). The trapezoidal rule
    leaves a stiff mode (omega h >> 1) alternating from step to step, a_{n+1} ~ -a_n, which a_{n-1} predicts
    to a fraction 4 / (omega h) of the constant-acceleration predictor's error. On a linear oscillator the
    first correction lands on the solution, so it is the predictor's error itself: with the tolerance
    between the two predictors' errors (from the closed-form recurrence below, not the C code), every step
    after the first converges on that one correction, and the motion is the trapezoidal rule's exactly.
    (150 steps: the alternation's envelope turns by 4 / (omega h) a step, 0.6 rad in all, so neither error
    passes through zero.)"""
    omega_h, amplitude, n = 1000.0, 1e-9, 150          # errors ~ (omega h)^2 x: a tolerance below 1
    omega = 2 * math.pi
    h = omega_h / omega
    # the trapezoidal rule on x'' = -omega^2 x: x1 = x0 + h v0 + h^2 / 4 (a0 + a1), v1 = v0 + h / 2 (a0 + a1)
    x, v, a = [amplitude], [0.0], [-omega ** 2 * amplitude]
    for _ in range(n):
        x1 = (x[-1] + h * v[-1] + h * h / 4 * a[-1]) / (1 + omega_h ** 2 / 4)
        a.append(-omega ** 2 * x1)
        v.append(v[-1] + h / 2 * (a[-2] + a[-1]))
        x.append(x1)
    x, a = np.array(x), np.array(a)
    constant = h * h / 4 * np.abs(a[2:] - a[1:-1])      # x_{n+1} - prediction, from step n >= 1
    two_back = h * h / 4 * np.abs(a[2:] - a[:-2])
    assert np.max(two_back) < 4.0 / omega_h * np.min(constant)
    tol = math.sqrt(np.max(two_back) * np.min(constant))
    inst = compiled(oscillator(), scheme=newmark()).instance()
    inst.reset(x=[amplitude])
    inst.initialize()
    inst.set_newton_tolerance(tol / inst.flat.nominal[0], 0.0)     # in units of the position's nominal
    res = inst.simulate(n, h)
    stats = inst.stats()
    # the first step predicts with constant acceleration (no step before it): a second correction
    assert stats["newton_iterations"] == 2 + (n - 1)
    np.testing.assert_allclose(res.x[:, 0], x[1:], rtol=1e-9, atol=1e-12 * amplitude)
