"""Uniformity machine: the tire rolling at fixed axle height, force variation and its harmonics.

As on a tire uniformity machine (SAE J332, ISO 13326), the rim is pressed onto a flat road to
the load (a static press at the start angle sets the axle height, then held), and rolls at low
speed. The forces the tire puts on the axle (hub forces, W frame: radial = Fz, lateral = Fy,
tangential = Fx) are recorded over whole revolutions after the speed ramp and a settling part,
resampled on a uniform grid of the tire's angle in contact, and reported as peak-to-peak
variation (of the signal made of harmonics 1..orders, as a machine's low-pass filter leaves it)
and the amplitude of each harmonic order.

The angle is the belt angle theta at the bottom of the wheel (the angle of the imperfection
splines, ftcas.tire.imperfections): with the rim spun by phi about its axle, theta = 90 deg - phi.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..tire.model import Tire
from .loading import RigError, _require_tread, load_deflection, press
from .rolling import RollingCase, free_rolling_radius, trajectory

RAMP = 0.05              # s: speed ramp of ftcas.rigs.rolling.trajectory
COMPONENTS = {"radial": "hub_force_z", "lateral": "hub_force_y", "tangential": "hub_force_x"}
SAMPLES_PER_REVOLUTION = 360


@dataclass
class UniformityResult:
    load_n: float
    speed_mps: float
    height_m: float
    rolling_radius_m: float
    revolutions: int
    angle_deg: np.ndarray          # tire angle in contact, one revolution, uniform grid
    forces: dict                   # component -> N over all revolutions, (revolutions, samples) rows
    mean_n: dict                   # component -> mean force, N
    peak_to_peak_n: dict           # component -> peak-to-peak of the harmonics 1..orders, N
    harmonics_n: dict              # component -> amplitude of orders 1..orders, N

    @property
    def orders(self) -> list[int]:
        return list(range(1, len(next(iter(self.harmonics_n.values()))) + 1))


def harmonics(signal: np.ndarray, revolutions: int, orders: int) -> np.ndarray:
    """Amplitudes of orders 1..orders of a signal sampled uniformly over whole revolutions."""
    spectrum = np.fft.rfft(signal) / len(signal)
    return 2 * np.abs(spectrum[revolutions * np.arange(1, orders + 1)])


def filtered(signal: np.ndarray, revolutions: int, orders: int) -> np.ndarray:
    """The signal made of its harmonics 1..orders only (no mean)."""
    spectrum = np.fft.rfft(signal)
    keep = np.zeros_like(spectrum)
    idx = revolutions * np.arange(1, orders + 1)
    keep[idx] = spectrum[idx]
    return np.fft.irfft(keep, n=len(signal))


def uniformity(tire: Tire, load: float = 4000.0, speed: float = 2.0, revolutions: int = 1, orders: int = 10,
               h: float = 1e-3, settle: float = 0.25, rolling_radius: float | None = None) -> UniformityResult:
    """Roll at fixed axle height for ``revolutions`` measured turns (after the ramp and ``settle`` turns).

    The spin is that of free rolling (the machine's road wheel is undriven), found from two short runs
    unless ``rolling_radius`` is given."""
    _require_tread(tire)
    if speed <= 0 or revolutions < 1 or orders < 1:
        raise RigError(f"uniformity needs speed > 0, revolutions >= 1, orders >= 1 (got {speed}, {revolutions}, "
                       f"{orders})")
    point = load_deflection(tire, [load])[0]
    height = tire.unloaded_radius - point.deflection_m
    rolling_radius = rolling_radius or free_rolling_radius(tire, speed, load, duration=0.25, h=h)
    omega = speed / rolling_radius
    turn = 2 * math.pi / omega
    if SAMPLES_PER_REVOLUTION * h > 2 * turn:
        raise RigError(f"time step {h:g} s too long for {speed:g} m/s: fewer than {SAMPLES_PER_REVOLUTION // 2} "
                       "steps a revolution")
    start = RAMP + settle * turn
    nsteps = int(math.ceil((start + revolutions * turn) / h)) + 1
    inst = press(tire, point.deflection_m, increments=10)
    inst.initialize()
    U = trajectory(tire, RollingCase(speed, load=load), height, rolling_radius, nsteps, h, ramp=RAMP)
    res = inst.simulate(nsteps, h, u=U, record_x=False, record_outputs="global")
    col = tire.flat.input_names
    spin = np.unwrap(np.arctan2(U[:, col.index("rim_rot_13")], U[:, col.index("rim_rot_11")]))
    spin0 = spin[np.searchsorted(res.t, start)]
    grid = spin0 + 2 * math.pi * np.arange(revolutions * SAMPLES_PER_REVOLUTION) / SAMPLES_PER_REVOLUTION
    names = tire.flat.global_output_names
    forces, mean, ptp, amps = {}, {}, {}, {}
    for comp, output in COMPONENTS.items():
        f = np.interp(grid, spin, res.g[:, names.index(output)])
        forces[comp] = f.reshape(revolutions, SAMPLES_PER_REVOLUTION)
        mean[comp] = float(f.mean())
        ptp[comp] = float(np.ptp(filtered(f, revolutions, orders)))
        amps[comp] = harmonics(f, revolutions, orders)
    angle = np.mod(90.0 - np.degrees(grid[:SAMPLES_PER_REVOLUTION]), 360.0)
    return UniformityResult(load, speed, height, rolling_radius, revolutions, angle, forces, mean, ptp, amps)
