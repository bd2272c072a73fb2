"""``ftcas rig stiffness|cleat|rolling-resistance|parking|run`` as subprocesses (coarse passenger tire)."""
import json

import numpy as np
import pytest

from helpers import COARSE, PNG_MAGIC, ROOT, assert_user_error, ftcas

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"


MOTION_HEADER = "t,x,y,z,yaw_deg,camber_deg,spin_rate\n"
R0 = 0.316           # unloaded outer radius of the passenger tire (m)


def test_stiffness_json():
    proc = ftcas("rig", "stiffness", PASSENGER, *COARSE, "--load", "4000", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert set(out) == {"model", "load_n", "vertical_n_per_m", "longitudinal_n_per_m", "lateral_n_per_m",
                        "torsional_nm_per_rad"}
    assert out["load_n"] == 4000.0
    assert all(out[k] > 0 for k in ("longitudinal_n_per_m", "lateral_n_per_m", "torsional_nm_per_rad"))
    assert 1e5 < out["vertical_n_per_m"] < 5e5


def test_cleat_one_speed_with_plot(tmp_path):
    png = tmp_path / "cleat.png"
    proc = ftcas("rig", "cleat", PASSENGER, *COARSE, "--speeds", "10", "--json", "--plot", png)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["cleat"] == {"height_m": 0.01, "width_m": 0.02}
    (run,) = out["runs"]
    assert run["speed_mps"] == 10.0
    assert run["peak_fz_n"] > 100 and run["peak_fx_n"] > 0
    assert 10 < len(run["t"]) <= 2000 and len(run["t"]) == len(run["fx_n"]) == len(run["fz_n"])
    f = np.array(run["frequency_hz"])
    assert len(f) > 5 and f.max() <= 300 and len(run["fx_spectrum"]) == len(run["fz_spectrum"]) == len(f)
    assert max(run["fz_spectrum"]) > 0
    assert png.read_bytes()[:8] == PNG_MAGIC


def test_rolling_resistance_one_speed():
    proc = ftcas("rig", "rolling-resistance", PASSENGER, *COARSE, "--speeds", "22.2", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["load_n"] == 4000.0
    (point,) = out["points"]
    assert point["speed_mps"] == 22.2
    assert 0.004 < point["coefficient"] < 0.02


def test_parking_torque():
    proc = ftcas("rig", "parking", PASSENGER, *COARSE, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert 50 < out["max_torque_nm"] < 400
    assert 10 < len(out["angle_deg"]) <= 500 and len(out["angle_deg"]) == len(out["mz_nm"])
    assert out["angle_deg"][-1] == pytest.approx(15.0, abs=0.1)


def test_run_standing_writes_outputs(tmp_path):
    motion = tmp_path / "standing.csv"
    z = R0 - 0.01
    motion.write_text(MOTION_HEADER + f"0,0,0,{z},0,0,0\n0.02,0,0,{z},0,0,0\n")
    out_csv = tmp_path / "out" / "run.csv"
    proc = ftcas("rig", "run", PASSENGER, *COARSE, "--motion", motion, "--out", out_csv, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["steps"] == 100 and out["out"] == str(out_csv) and "road_force_z" in out["signals"]
    lines = out_csv.read_text().splitlines()
    assert lines[0].startswith("#") and "units" in lines[0]
    header = lines[1].split(",")
    assert header == ["t"] + out["signals"]
    data = np.loadtxt(out_csv, delimiter=",", comments="#", skiprows=2)
    assert data.shape == (101, len(header))
    assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(0.02)
    fz = data[:, header.index("road_force_z")]
    assert fz.min() > 1000
    assert fz.max() - fz.min() < 0.05 * fz.mean()


@pytest.mark.parametrize("body, where", [
    ("t,x,y,z,yaw_deg,camber_deg\n0,0,0,0.3,0,0\n0.1,0,0,0.3,0,0\n", ":1:"),          # no spin_rate column
    (MOTION_HEADER + "0,0,0,0.3,0,0,0\n0.02,0,0,0.3,0,0,0\n0.01,0,0,0.3,0,0,0\n", ":4:"),   # t goes back
    (MOTION_HEADER + "0,0,0,0.3,0,0,0\n0.02,0,zero,0.3,0,0,0\n", ":3:"),              # text in a number
    (MOTION_HEADER + "0,0,0,0.3,0,0,0\n", "line 2"),                                   # one row
])
def test_run_bad_motion_exits_2(tmp_path, body, where):
    motion = tmp_path / "bad_motion.csv"
    motion.write_text(body)
    proc = ftcas("rig", "run", PASSENGER, *COARSE, "--motion", motion, "--out", tmp_path / "o.csv")
    assert_user_error(proc)
    assert "bad_motion.csv" in proc.stderr and where in proc.stderr
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize("args", [
    ("parking", PASSENGER, "--angle", "50"),
    ("parking", PASSENGER, "--angle", "0"),
    ("cleat", PASSENGER, "--speeds", "10,0"),
    ("cleat", PASSENGER, "--height", "-0.01"),
    ("rolling-resistance", PASSENGER, "--speeds", "abc"),
    ("stiffness", PASSENGER, "--load", "0"),
    ("run", PASSENGER, "--motion", "nothere.csv", "--out", "o.csv"),
])
def test_bad_arguments_exit_2(args):
    assert_user_error(ftcas("rig", *args))


def test_static_on_a_cleat_envelops_it():
    """Pressed onto a 10 mm cleat the tire carries the same load at a smaller deflection from the ground
    plane than on the flat plate, but more than 10 mm less would mean it never reached the ground."""
    flat = ftcas("rig", "static", PASSENGER, *COARSE, "--load", "3000", "--json")
    cleat = ftcas("rig", "static", PASSENGER, *COARSE, "--load", "3000", "--road",
                  "cleat:height=0.01,width=0.02,x0=0", "--json")
    assert flat.returncode == 0 and cleat.returncode == 0, cleat.stderr
    d_flat = json.loads(flat.stdout)["points"][0]["deflection_m"]
    d_cleat = json.loads(cleat.stdout)["points"][0]["deflection_m"]
    assert d_flat - 0.01 < d_cleat < d_flat


def test_bad_road_spec_is_a_usage_error():
    assert_user_error(ftcas("rig", "static", PASSENGER, *COARSE, "--road", "moon"))
