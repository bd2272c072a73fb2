"""Smooth stand-ins for max and step, for the smooth (optimisation) variants of non-smooth elements."""
from __future__ import annotations

import casadi as ca


def smooth_relu(x, eps):
    """max(x, 0) rounded over about eps: (x + sqrt(x^2 + eps^2)) / 2, infinitely differentiable."""
    return 0.5 * (x + ca.sqrt(x * x + eps * eps))


def smooth_step(x, eps):
    """The step x > 0 rounded over about eps (the derivative of smooth_relu)."""
    return 0.5 * (1 + x / ca.sqrt(x * x + eps * eps))
