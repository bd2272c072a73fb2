"""``ftcas modes`` and ``ftcas bench belt`` as subprocesses: ring theory, the mode plot, user errors."""
import json
import math

import pytest

from helpers import PNG_MAGIC, ROOT, assert_user_error, ftcas

RING = ROOT / "models" / "validation" / "ring_foundation.tir"
CHAIN = ROOT / "models" / "examples" / "spring_chain.py"

# ring on an elastic foundation (Gong 1993; Pacejka, Tire and Vehicle Dynamics, ch. 9)
R, RHOA, EI, PB, CV, CW = 0.30, 3.7, 5.0, 33.0e3, 2.0e6, 3.65e5
SIGMA0 = PB * R
TABLE_HZ = [50.0, 90.0, 115.3, 135.0, 156.7, 181.6, 209.9]


def ring_hz(n: int) -> float:
    k = n * n * (n * n - 1) ** 2 * EI / R ** 4 + n * n * (n * n - 1) * SIGMA0 / R ** 2 + n * n * CV + CW
    return math.sqrt(k / (RHOA * (n * n + 1))) / (2 * math.pi)


@pytest.fixture(scope="module")
def ring_run(tmp_path_factory):
    png = tmp_path_factory.mktemp("modes") / "plots" / "ring_modes.png"
    proc = ftcas("modes", RING, "--json", "--plot", png)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout), png      # exactly one JSON object on stdout


def test_closed_form_matches_the_published_table():
    for n, f in enumerate(TABLE_HZ):
        assert ring_hz(n) == pytest.approx(f, abs=0.06)


def test_modes_json_ring_within_one_percent_of_ring_theory(ring_run):
    out, _ = ring_run
    assert set(out) == {"model", "speed_mps", "modes"}
    assert out["model"] == str(RING) and out["speed_mps"] == 0.0
    modes = out["modes"]
    keys = {"frequency_hz", "damping_ratio", "plane", "n", "label", "direction", "frequency_fixed_hz", "multiplicity"}
    assert all(set(m) == keys for m in modes)
    freqs = [m["frequency_hz"] for m in modes]
    assert freqs == sorted(freqs)
    for n in range(7):
        mode = next(m for m in modes if m["plane"] == "in" and m["n"] == n and m["label"] != "extension")
        assert mode["frequency_hz"] == pytest.approx(ring_hz(n), rel=0.01), n
        assert mode["multiplicity"] == (1 if n == 0 else 2)         # sin / cos pair for n >= 1
        assert mode["frequency_fixed_hz"] == mode["frequency_hz"]   # rim at rest
        assert abs(mode["damping_ratio"]) < 1e-6                     # undamped ring
    assert {m["plane"] for m in modes} == {"in", "out"}


def test_modes_plot_is_a_png(ring_run):
    _, png = ring_run
    data = png.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 10_000


def test_modes_table_on_a_spinning_rim():
    proc = ftcas("modes", RING, "--speed", "10", "--fmax", "120", "--segments", "60")
    assert proc.returncode == 0, proc.stderr
    for word in ("f rim (Hz)", "f fixed (Hz)", "damping ratio", "translation", "forward", "backward", "60 segments"):
        assert word in proc.stdout, word


@pytest.mark.parametrize("model, message", [(CHAIN, "tire property file (.tir)"),
                                            (ROOT / "models" / "no_such_tire.tir", "no such tire property file")])
def test_modes_needs_an_existing_tir_file(model, message):
    proc = ftcas("modes", model)
    assert_user_error(proc)
    assert message in proc.stderr


@pytest.mark.parametrize("args", [["--speed", "-5"], ["--fmax", "0"], ["--pressure", "-1"], ["--speed", "nan"],
                                  ["--segments", "0"], ["--shapes", "-1"], ["--plot", "modes.txt"]])
def test_modes_bad_arguments(args):
    proc = ftcas("modes", RING, *args)
    assert_user_error(proc)
    assert "argument " + args[0] in proc.stderr


def test_modes_segments_out_of_range_is_a_model_error():
    proc = ftcas("modes", RING, "--segments", "10", "--json")
    assert_user_error(proc)
    assert "belt_segments" in proc.stderr
    assert json.loads(proc.stdout)["exit_code"] == 2


@pytest.mark.parametrize("args", [["modes", "--help"], ["bench", "belt", "--help"]])
def test_help(args):
    proc = ftcas(*args)
    assert proc.returncode == 0, proc.stderr
    assert "usage: ftcas" in proc.stdout


def test_bench_belt_json_smoke():
    proc = ftcas("bench", "belt", "--model", RING, "--segments", "60", "--steps", "20", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    for key in ("model", "segments", "shapes", "unknowns", "jacobian_nnz", "lu_nnz", "residual_jacobian_us",
                "residual_us", "step_us", "newton_per_step", "rtf"):
        assert key in out, key
    assert out["segments"] == 60 and out["shapes"] == 0 and out["unknowns"] >= 4 * 60
    assert out["lu_nnz"] >= out["jacobian_nnz"] > 0
    assert out["residual_jacobian_us"] > 0 and out["residual_us"] > 0 and out["step_us"] > 0
    assert out["newton_per_step"] >= 1 and out["rtf"] > 0


def test_bench_belt_rejects_a_py_model():
    assert_user_error(ftcas("bench", "belt", "--model", CHAIN))
