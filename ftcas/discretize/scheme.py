"""Implicit time integration schemes of the generalized-alpha family.

One residual serves all of them (Chung and Hulbert 1993, J. Appl. Mech. 60):

    M a_{n+1-am} + f(q_{n+1-af}, v_{n+1-af}, z_{n+1-af}, ...) = 0
    q_{n+1} = q_n + h v_n + h^2 [(1/2 - beta) a_n + beta a_{n+1}]
    v_{n+1} = v_n + h [(1 - gamma) a_n + gamma a_{n+1}]

with x_{n+1-a} = (1-a) x_{n+1} + a x_n. First-order states use the same gamma and the same
alpha weights (Jansen, Whiting and Hulbert 2000): z_{n+1} = z_n + h [(1-gamma) z'_n + gamma z'_{n+1}],
C z'_{n+1-am} = g(...)_{n+1-af}; with am <= af <= 1/2 that is unconditionally stable and second
order for both kinds of state, so Maxwell elements and temperatures ride in the same step.

* ``newmark()``: average acceleration (am = af = 0, beta = 1/4, gamma = 1/2): trapezoidal rule,
  no numerical damping, energy-conserving on linear undamped systems.
* ``generalized_alpha(rho_inf)``: spectral radius rho_inf at h*omega -> infinity, optimal low-mode accuracy.
* ``hht(alpha)``: Hilber-Hughes-Taylor, alpha in [-1/3, 0].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ModelError


@dataclass(frozen=True)
class Scheme:
    name: str
    alpha_m: float
    alpha_f: float
    beta: float
    gamma: float

    def jacobian_coefficients(self, h: float) -> dict[str, float]:
        """d(residual)/d(unknown at n+1) factors: mass, capacity, position, velocity."""
        return {
            "mass": (1 - self.alpha_m) / (self.beta * h * h),
            "capacity": (1 - self.alpha_m) / (self.gamma * h),
            "q": 1 - self.alpha_f,
            "v": (1 - self.alpha_f) * self.gamma / (self.beta * h),
        }

    def period_ratio(self, omega_h: float) -> float:
        """Numerical/true period of an undamped oscillator for Newmark (alpha = 0) schemes.

        The displacement obeys x_{n+1} - 2 A x_n + x_{n-1} = 0 with
        A = 1 - (Omega^2/2) / (1 + beta Omega^2) (gamma = 1/2), so the numerical frequency is
        arccos(A)/h (Hughes, The Finite Element Method, sec. 9.3).
        """
        if self.alpha_m or self.alpha_f or self.gamma != 0.5:
            raise ValueError("closed-form period ratio implemented for Newmark schemes with gamma = 1/2")
        big = omega_h
        a = 1.0 - 0.5 * big * big / (1.0 + self.beta * big * big)
        return big / math.acos(a)


def newmark(beta: float = 0.25, gamma: float = 0.5) -> Scheme:
    # beta < (gamma + 1/2)^2 / 4 is allowed (linear acceleration, beta = 1/6) but only
    # conditionally stable; beta = 0 (explicit) has no place in a q-unknown implicit step
    if gamma < 0.5 or beta <= 0:
        raise ModelError(f"Newmark needs gamma >= 1/2 and beta > 0, got beta={beta}, gamma={gamma}")
    return Scheme("newmark", 0.0, 0.0, beta, gamma)


def generalized_alpha(rho_inf: float = 0.8) -> Scheme:
    if not 0.0 <= rho_inf <= 1.0:
        raise ModelError(f"generalized-alpha rho_inf must be in [0, 1], got {rho_inf}")
    am = (2 * rho_inf - 1) / (rho_inf + 1)
    af = rho_inf / (rho_inf + 1)
    gamma = 0.5 - am + af
    beta = 0.25 * (1 - am + af) ** 2
    return Scheme(f"generalized-alpha(rho_inf={rho_inf:g})", am, af, beta, gamma)


def hht(alpha: float = -0.1) -> Scheme:
    if not -1.0 / 3.0 <= alpha <= 0.0:
        raise ModelError(f"HHT alpha must be in [-1/3, 0], got {alpha}")
    return Scheme(f"hht(alpha={alpha:g})", 0.0, -alpha, 0.25 * (1 - alpha) ** 2, 0.5 - alpha)


def scheme_from_name(spec: str) -> Scheme:
    """'newmark', 'generalized-alpha[:rho]', 'hht[:alpha]'."""
    name, _, arg = spec.partition(":")
    name = name.strip().lower()
    if name in ("newmark", "average-acceleration", "trapezoidal"):
        return newmark()
    if name in ("generalized-alpha", "galpha", "generalized_alpha"):
        return generalized_alpha(float(arg) if arg else 0.8)
    if name == "hht":
        return hht(float(arg) if arg else -0.1)
    raise ModelError(f"unknown integration scheme {spec!r}; use newmark, generalized-alpha[:rho_inf] or hht[:alpha]")


@dataclass(frozen=True)
class NewtonOptions:
    """Convergence test: with e = max_i |dx_i| / (tol * nominal_i + rtol * |x_i|) of a correction dx,
    e <= 1, or, from the third correction on, the error left after it as the iteration's contraction
    theta = e / e_before says: theta <= 1/4 and e theta / (1 - theta) <= 1 (Hairer and Wanner's test).

    ``reuse_factors``: a step starts from the LU factors of the step before (same step size) and
    refactors only when the corrections stop shrinking fast; a step that fails on old factors is
    retried on fresh ones. The result is the same within the tolerance; the cost is lower where the
    iteration matrix changes slowly (a rolling tire: some 0.3 factorisations a step instead of 1.05).
    ``reuse_steps``: factors serve at most this many steps after the one they were made in, after which
    a step starts on fresh ones: older factors cost more iterations than a factorisation saves (the
    real-time benchmark: best at 4 on its rt set, 5 on its standard one; ``ftcas bench``).
    ``fix_switched_rows``: while a step iterates on kept factors, the first-order states whose Jacobian row
    depends on their element's modes (a friction slider: stick or slide) and whose modes have switched since
    the factorisation take their corrections from their own present rows (Kernel.mode_rows): the kept
    factors' rows of them are of the other mode, and the sliders would converge slowest of all unknowns
    (the benchmark's rt set at 1e-5: 3.04 instead of 2.97 Newton iterations a step but 0.23 instead of 0.31
    factorisations, and the hub forces within 0.48 N of the 1e-12 roll instead of 4 N).
    ``cyclic_reuse_steps``: in a model with a cyclic symmetry (System.cyclic_symmetry: a tire, one ring a system)
    kept factors serve up to this many steps instead of ``reuse_steps``: a step at another phase solves with them
    in the shifted numbering, as if they had been made with the contact patch where it is now (to half a
    segment), so their age no longer costs iterations; the contraction test still refactors where they stop
    serving (the cleat, a changed operating condition), and keeps the set it replaces as a second one where
    that stopped serving far from its own phase (``cyclic_second_set_angle``: it serves the phases between). 0: the
    symmetry is not used (the benchmark's rt set: 0.02 instead of 0.23 factorisations a step for 3.01 instead
    of 3.04 Newton iterations; a quarter car on its free rim: 0.09 instead of 0.36 and 3.1 instead of 3.5).
    ``cyclic_second_set_angle``: how far (rad of the ring's phase) from their own phase factors must stop serving
    to be kept as the second set, and at least a quarter segment; nearer, they are stale (the state moved on) and
    replaced. An angle, not only a fraction of a segment: a quarter segment at 60 segments (1.5 degrees, 8 mm of
    a passenger tire's tread), so a ring of 120 segments or more, whose steps never lie that far from a set's
    phase, keeps one set (the benchmark's 0.2 s rolls at 120 / 240 segments: 0.152 / 0.145 -> 0.100 / 0.090
    factorisations a step, 15-16 % faster; a quarter car at 240 segments 0.129 -> 0.101), and a ring of 60 or
    fewer keeps its quarter segment (the angle alone, a tenth of a segment at 24: a quarter car's factorisations
    a step 0.054 -> 0.061)."""
    tol: float = 1e-10
    rtol: float = 1e-10
    max_iter: int = 12
    max_halvings: int = 6
    pivot_tol: float = 1e-13
    reuse_factors: bool = True
    reuse_steps: int = 4
    fix_switched_rows: bool = True
    cyclic_reuse_steps: int = 1000
    cyclic_second_set_angle: float = 2 * math.pi / 240

    def __post_init__(self):
        a = self.cyclic_second_set_angle
        if isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a) or a < 0:
            raise ModelError(f"NewtonOptions.cyclic_second_set_angle must be a finite angle >= 0 (rad), got {a!r}")
        c = self.cyclic_reuse_steps
        if isinstance(c, bool) or not isinstance(c, int) or c < 0:
            raise ModelError(f"NewtonOptions.cyclic_reuse_steps must be a whole number >= 0, got {c!r}")
        if isinstance(self.reuse_steps, bool) or not isinstance(self.reuse_steps, int) or self.reuse_steps < 0:
            raise ModelError(f"NewtonOptions.reuse_steps must be a whole number >= 0, got {self.reuse_steps!r}")
