"""``ftcas rig static|footprint|slip`` as subprocesses: load-deflection, footprint, slip forces, user errors."""
import json

import pytest

from helpers import COARSE, PNG_MAGIC, ROOT, assert_user_error, ftcas

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"
BRUSH = ROOT / "models" / "validation" / "brush_limit.tir"
RING = ROOT / "models" / "validation" / "ring_foundation.tir"


def test_static_deflections_increase_with_load(tmp_path):
    png = tmp_path / "static.png"
    proc = ftcas("rig", "static", PASSENGER, *COARSE, "--load", "2000,4000", "--json", "--plot", png)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["model"] == str(PASSENGER)
    points = out["points"]
    assert [p["load_n"] for p in points] == [2000.0, 4000.0]
    d = [p["deflection_m"] for p in points]
    assert 0.004 < d[0] < d[1] < 0.025
    assert png.read_bytes()[:8] == PNG_MAGIC


def test_static_table():
    proc = ftcas("rig", "static", PASSENGER, *COARSE, "--load", "3000")
    assert proc.returncode == 0, proc.stderr
    assert "deflection (mm)" in proc.stdout and "3000" in proc.stdout


def test_footprint_length(tmp_path):
    png = tmp_path / "footprint.png"
    proc = ftcas("rig", "footprint", PASSENGER, *COARSE, "--load", "4000", "--json", "--plot", png)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert set(out) == {"load_n", "deflection_m", "length_m", "width_m", "area_m2"}
    assert 0.08 < out["length_m"] < 0.2
    assert 0.0 < out["width_m"] < 0.25 and out["area_m2"] > 0
    assert out["load_n"] == pytest.approx(4000, rel=0.05)
    assert png.read_bytes()[:8] == PNG_MAGIC


def test_slip_lateral_force_opposes_alpha_and_grows(tmp_path):
    png = tmp_path / "slip.png"
    proc = ftcas("rig", "slip", BRUSH, "--alpha", "1,4", "--load", "4000", "--speed", "5", "--duration", "0.2",
                 "--step", "2.5e-4", "--json", "--plot", png)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert 0.08 < out["contact_length_m"] < 0.2
    assert 0.29 < out["rolling_radius_m"] < 0.32
    points = out["points"]
    assert [(p["alpha_deg"], p["kappa"]) for p in points] == [(1.0, 0.0), (4.0, 0.0)]
    keys = {"alpha_deg", "kappa", "fx_n", "fy_n", "fz_n", "mx_nm", "my_nm", "mz_nm"}
    assert all(set(p) == keys for p in points)
    fy = [p["fy_n"] for p in points]
    assert fy[0] < 0 and fy[1] < 0                     # ISO: positive slip angle, negative lateral force
    assert abs(fy[1]) > abs(fy[0])
    assert all(p["fz_n"] == pytest.approx(4000, rel=0.05) for p in points)
    assert png.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize("args", [
    ("slip", BRUSH, "--alpha", "45"),
    ("slip", BRUSH, "--kappa", "1.5"),
    ("slip", BRUSH, "--camber", "70"),
    ("slip", BRUSH, "--speed", "0"),
    ("static", BRUSH, "--load", "2000,-1"),
    ("footprint", BRUSH, "--load", "0"),
    ("static", ROOT / "nothere.tir"),
])
def test_bad_arguments_exit_2(args):
    assert_user_error(ftcas("rig", *args))


def test_tire_without_tread_exits_2():
    proc = ftcas("rig", "static", RING)
    assert_user_error(proc)
    assert "FTCAS_TREAD" in proc.stderr


def test_load_the_tire_cannot_carry_exits_2():
    proc = ftcas("rig", "static", PASSENGER, *COARSE, "--load", "1e6", "--json")
    assert_user_error(proc)
    assert "cannot carry" in proc.stderr
    assert json.loads(proc.stdout)["exit_code"] == 2
