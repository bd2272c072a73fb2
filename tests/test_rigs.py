"""The default passenger tire on the virtual rigs, against the public figures of validation.md section 3."""
import math

import numpy as np
import pytest

from ftcas.rigs.loading import footprint, load_deflection, press, stiffness
from ftcas.rigs.rolling import (RollingCase, cleat_run, free_rolling_radius, parking, roll, rolling_resistance,
                                trajectory)
from ftcas.road import Cleat
from ftcas.tire.model import Tire
from helpers import ROOT

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"
COARSE = dict(segments=60, shapes=3, blocks=24, strips=8)     # test numerics: same physics, fewer elements


@pytest.fixture(scope="module")
def tire():
    return Tire.from_file(PASSENGER, **COARSE)


def test_static_stiffness_and_footprint(tire):
    k = stiffness(tire, 4000.0)
    # a 205/55 R16 at 2.5 bar: stiffer than the 205/60 R15 template at 2.2 bar (200/300/100 kN/m)
    assert 150e3 < k.vertical_n_per_m < 400e3
    assert 200e3 < k.longitudinal_n_per_m < 500e3
    assert 80e3 < k.lateral_n_per_m < 250e3
    assert 2e3 < k.torsional_nm_per_rad < 1.5e4
    fp = footprint(tire, 4000.0)
    assert 0.10 < fp.length_m < 0.20
    # contact length L ~ 2 sqrt(R0 delta)
    assert fp.length_m == pytest.approx(2 * math.sqrt(tire.unloaded_radius * fp.deflection_m), rel=0.15)
    assert fp.width_m <= tire.params.tread_width + 1e-9


def test_cornering_stiffness_and_free_rolling(tire):
    radius = free_rolling_radius(tire, 10.0, 4000.0)
    assert tire.unloaded_radius - 0.02 < radius < tire.unloaded_radius        # just under R0
    free = roll(tire, RollingCase(10.0, load=4000.0), rolling_radius=radius)
    tail = len(free.t) // 3
    fz = free.forces["fz_n"][-tail:]
    assert np.ptp(fz) < 0.03 * fz.mean()                    # a steady state is reached
    assert abs(free.steady()["fx_n"]) < 30.0
    r = roll(tire, RollingCase(10.0, alpha_deg=1.0, load=4000.0), rolling_radius=radius).steady()
    c_fa = -r["fy_n"]                                       # N/deg
    assert 600 < c_fa < 1100                                # Pacejka table A3.1: 803 N/deg at 4 kN
    assert r["mz_nm"] > 0                                   # aligning


def test_rolling_resistance_at_80_kmh(tire):
    (rr,) = rolling_resistance(tire, [80 / 3.6], 4000.0)
    assert 0.006 < rr.coefficient < 0.015


def test_parking_torque(tire):
    result = parking(tire, 4000.0, max_angle_deg=15.0)
    assert 100 < result.max_torque_nm < 300
    # the torque builds up and saturates as the patch slides: the last third is close to the peak
    tail = np.abs(result.mz_nm[-len(result.mz_nm) // 3:])
    assert tail.min() > 0.8 * result.max_torque_nm


def test_cleat_response_converges_in_the_step_size():
    base = Tire.from_file(PASSENGER, **COARSE)
    tire = Tire(base.params, name="passenger_cleat", road=Cleat(x0=1.0, height_m=0.01, width=0.02))
    coarse, fine = cleat_run(tire, 10.0, h=2e-4), cleat_run(tire, 10.0, h=1e-4)
    assert fine.peak_fz_n > 300 and fine.peak_fx_n > 100
    assert coarse.peak_fz_n == pytest.approx(fine.peak_fz_n, rel=0.02)
    assert coarse.peak_fx_n == pytest.approx(fine.peak_fx_n, rel=0.02)
    # the response carries the belt's modes, not just the quasi-static envelope
    band = (fine.frequency_hz > 30) & (fine.frequency_hz < 200)
    assert fine.fz_spectrum[band].max() > 0.01 * fine.peak_fz_n


def _wave_behind_and_ahead(tire, speed):
    f = tire.flat
    point = load_deflection(tire, [4000.0])[0]
    height = tire.unloaded_radius - point.deflection_m
    inst = press(tire, point.deflection_m, increments=10)
    inst.initialize()
    h, n = 1e-4, 2500
    U = trajectory(tire, RollingCase(speed, load=4000.0), height, tire.unloaded_radius - point.deflection_m / 3,
                   n, h, ramp=0.1)
    inst.simulate(n, h, u=U, record_x=False, record_outputs=False)
    w = inst.x[tire.belt_dofs[:, 2]]
    rot = U[-1, [f.input_names.index(f"rim_rot_{i}{j}") for i in range(1, 4) for j in range(1, 4)]].reshape(3, 3)
    th = tire.theta
    pos = ((tire.radius + w)[:, None] * np.stack([np.cos(th), 0 * th, -np.sin(th)], 1)) @ rot.T
    angle = np.degrees(np.arctan2(pos[:, 0], -pos[:, 2]))      # 0 at the contact, positive ahead
    behind = (angle < -25) & (angle > -120)
    ahead = (angle > 25) & (angle < 120)
    return np.ptp(w[behind]), np.ptp(w[ahead])


def test_standing_wave_only_above_the_critical_speed():
    """Default tire: kappa = 0.3, closed-form V_cr = sqrt((sigma0 + 2 sqrt(c_v EI)) / (rhoA (1 - kappa))) ~ 81 m/s."""
    tire = Tire.from_file(PASSENGER, segments=90, shapes=0, blocks=24, strips=8)
    p = tire.params
    sigma0 = p.inflation_pressure * p.pressurized_width * p.belt_radius
    c_v = p.sidewall_radial_stiffness + p.sidewall_radial_stiffness_per_pressure * p.inflation_pressure
    v_cr = math.sqrt((sigma0 + 2 * math.sqrt(c_v * p.belt_in_plane_bending_stiffness))
                     / (p.belt_mass_per_length * (1 - p.centrifugal_tension_share)))
    below, _ = _wave_behind_and_ahead(tire, 0.6 * v_cr)
    above, ahead = _wave_behind_and_ahead(tire, 1.15 * v_cr)
    assert below < 3e-3                  # a smooth belt behind the patch
    assert above > 5 * below and above > 2 * ahead


def test_drum_with_a_cleat():
    """Outer drum of 1 m radius: deeper static deflection than on the flat road at the same load (less
    area), and the cleat on the turning drum hits the fixed axle when the drum has carried it there."""
    from ftcas.road import Drum
    base = Tire.from_file(PASSENGER, **COARSE)
    smooth = Tire(base.params, name="passenger_smooth_drum", road=Drum(radius=1.0))
    d_drum = load_deflection(smooth, [4000.0])[0].deflection_m
    d_flat = load_deflection(base, [4000.0])[0].deflection_m
    assert d_drum > d_flat
    drum = Tire(base.params, name="passenger_drum", road=Drum(radius=1.0, cleat_height=0.01, cleat_width=0.02))
    run = cleat_run(drum, 10.0, h=2e-4, lead=0.3, trail=0.4)
    assert run.peak_fz_n > 300
    t_peak = run.t[np.argmax(np.abs(run.fz_n - run.fz_n[0]))]
    assert t_peak == pytest.approx(0.3 / 10.0, abs=0.012)          # lead / speed, within half a contact length


def test_loaded_modes_split_the_degenerate_pairs(tire):
    """On the road the patch breaks the ring's symmetry: pairs that coincide on a free fixed rim split."""
    from ftcas.rigs.modes import tire_modes
    unloaded = [m for m in tire_modes(tire, fmax_hz=110) if m.plane == "in" and m.n == 2 and m.label == "bending"]
    loaded = [m for m in tire_modes(tire, fmax_hz=110, load=4000.0)
              if m.plane == "in" and m.n == 2 and m.label == "bending"]
    assert len(unloaded) == 1 and unloaded[0].multiplicity == 2
    assert len(loaded) == 2 and abs(loaded[0].frequency_hz - loaded[1].frequency_hz) > 1.0
