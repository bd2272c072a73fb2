"""Tread patterns (ftcas.tire.pattern): bitmap land ratio, grey heights, circumferential grooves, bad bitmaps."""
import math

import numpy as np
import pytest
from matplotlib.image import imsave

from ftcas.io.tir import PropertyFileError
from ftcas.rigs.loading import footprint
from ftcas.tire.assembly import tread_layout
from ftcas.tire.model import Tire
from helpers import PNG_MAGIC, ROOT, assert_user_error, ftcas

PASSENGER = ROOT / "models" / "passenger_205_55R16.tir"
COARSE = dict(segments=60, shapes=0, blocks=24, strips=8)


def patterned_file(tmp_path, body: str, name: str = "patterned") -> str:
    path = tmp_path / f"{name}.tir"
    path.write_text(PASSENGER.read_text() + "[FTCAS_TREAD_PATTERN]\n" + body)
    return str(path)


def blocks_bitmap(tmp_path, name="pattern.png", grey=1.0) -> tuple[str, float]:
    """Diagonal blocks between grooves, 64 x 97 pixels (not a multiple of the block grid): its land ratio."""
    rows, cols = np.mgrid[0:64, 0:97]
    land = ((cols + rows // 2) % 24 >= 7) & (rows % 16 >= 3)
    image = np.where(land, grey, 0.0)
    imsave(tmp_path / name, image, cmap="gray", vmin=0.0, vmax=1.0)
    return name, float(land.mean())


def test_contact_area_ratio_is_the_bitmaps_land_ratio(tmp_path):
    name, ratio = blocks_bitmap(tmp_path)
    assert 0.4 < ratio < 0.8
    path = patterned_file(tmp_path, f"tread_pattern_bitmap = '{name}'\ntread_pattern_length = 0.0798\n")
    tire = Tire.from_file(path, **COARSE)
    lay = tread_layout(tire.params)
    cells = tire.params.segments * COARSE["blocks"]
    assert lay["land"].min() < 0.9 < lay["land"].max()            # cells straddle the bitmap's grooves
    area_ratio = np.sum(lay["area"] * lay["land"]) / (cells * lay["area"])
    assert area_ratio == pytest.approx(ratio, rel=0.02)
    assert np.all(lay["height_loss"] < 1e-12)                      # black and white: land at full height
    blocks = tire.system.arrays["tread"]
    assert blocks.count == lay["count"]
    assert np.sum(blocks.params["area"]) == pytest.approx(area_ratio * tire.params.tread_width * 2 * math.pi
                                                          * tire.params.belt_radius, rel=1e-9)


def test_grey_land_is_lower_by_its_darkness(tmp_path):
    name, _ = blocks_bitmap(tmp_path, grey=0.5)
    path = patterned_file(tmp_path, f"tread_pattern_bitmap = '{name}'\ntread_pattern_depth = 0.008\n")
    tire = Tire.from_file(path, **COARSE)
    heights = tire.system.arrays["tread"].params["height"]
    assert heights == pytest.approx(tire.params.tread_height - 0.5 * 0.008, abs=0.002 * 0.008)


def test_circumferential_grooves_remove_the_blocks_in_their_lanes(tmp_path):
    width = 0.160 / 8                                              # one strip of the block grid
    centres = (-1.5 * width, 2.5 * width)
    rows = "\n".join(f"  {c:.6f} {width:.6f}" for c in centres)
    tire = Tire.from_file(patterned_file(tmp_path, f"circumferential_grooves = {{y_center width\n{rows}\n}}\n"),
                          **COARSE)
    lay = tread_layout(tire.params)
    lanes = np.unique(np.round(lay["y"], 6))
    assert len(lanes) == 6 and not any(np.isclose(lanes, c).any() for c in centres)
    assert lay["land"] == pytest.approx(1.0, abs=1e-4)            # the neighbours keep their land
    fp = footprint(tire, 4000.0)                                  # the footprint only touches on land
    assert fp.y.size > 0
    assert not any(np.any(np.abs(fp.y - c) < 0.5 * width - 1e-6) for c in centres)


def test_cli_footprint_plot_of_a_patterned_tire(tmp_path):
    name, _ = blocks_bitmap(tmp_path)
    path = patterned_file(tmp_path, f"tread_pattern_bitmap = '{name}'\ntread_pattern_length = 0.0798\n")
    out = tmp_path / "fp.png"
    proc = ftcas("rig", "footprint", path, "--segments", "60", "--shapes", "0", "--blocks", "24", "--plot", out,
                 "--json")
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes()[:8] == PNG_MAGIC


@pytest.mark.parametrize("case", ["missing", "unreadable"])
def test_bad_bitmaps_name_the_key_and_the_file(tmp_path, case):
    if case == "unreadable":
        (tmp_path / "pattern.png").write_bytes(b"not a png at all")
    path = patterned_file(tmp_path, "tread_pattern_bitmap = 'pattern.png'\n", f"bad_{case}")
    message = "no such bitmap file" if case == "missing" else "cannot read the bitmap"
    line = len(PASSENGER.read_text().splitlines()) + 2
    with pytest.raises(PropertyFileError, match=rf"bad_{case}\.tir:{line}: \[FTCAS_TREAD_PATTERN\] "
                                                rf"tread_pattern_bitmap: .*pattern\.png: {message}"):
        Tire.from_file(path)
    proc = ftcas("rig", "footprint", path)
    assert_user_error(proc)
    assert "tread_pattern_bitmap" in proc.stderr
