"""The renderer's benchmark rows (schema only: speed is measured, never asserted)."""

import numpy as np

from render.bench import bench_rows, psnr, sloshing_glass


def test_bench_rows_schema_and_quality():
    rows = bench_rows(sizes=[(96, 54)], particles=1500, frames=2)
    assert len(rows) == 1
    row = rows[0]
    for key in ("width", "height", "particles", "ms_per_frame", "ms_volume", "ms_raycast", "psnr_db"):
        assert key in row
    assert (row["width"], row["height"], row["particles"]) == (96, 54, 1500)
    assert row["ms_per_frame"] > 0 and row["ms_volume"] > 0 and row["ms_raycast"] > 0
    assert row["psnr_db"] > 30.0  # the fast render is close to the slow reference


def test_bench_scene_and_psnr():
    pos, spacing = sloshing_glass(4000)
    assert pos.shape == (4000, 3) and spacing > 0
    assert (pos[:, 0] ** 2 + pos[:, 2] ** 2 < 0.06 ** 2).all()
    a = np.zeros((4, 4, 3), np.uint8)
    b = a.copy()
    b[0, 0, 0] = 255
    assert psnr(a, a) == float("inf")
    assert abs(psnr(a, b) - 10 * np.log10(48)) < 1e-9
