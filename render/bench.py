"""Renderer benchmark: ms per frame (volume build and ray cast apart) and quality against a slow
high-quality reference render of the same frame (PSNR). Rows feed `python -m app bench --json`."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from render.config import CameraConfig, RenderConfig

GLASS = {"kind": "glass", "position": (0.0, 0.0, 0.0), "yaw": 0.0, "radius": 0.06, "height": 0.15,
         "size": (0.12, 0.15, 0.12)}


def lattice_spacing(particles: int, radius: float, fill: float) -> float:
    """Spacing at which `particles` on a cubic lattice fill a cylinder of radius and height fill."""
    return (math.pi * radius * radius * fill / particles) ** (1.0 / 3.0)


def sloshing_glass(particles: int = 10000, radius: float = 0.058,
                   fill: float = 0.09) -> tuple[np.ndarray, float]:
    """Exactly `particles` particles of water in a glass whose surface is tilted and rippled, with
    a few drops above it: a frame like the kiosk's. Returns (positions (N, 3) float32, spacing)."""
    s = lattice_spacing(particles, radius, fill)
    lo, hi = 0.5 * fill, 2.0 * fill  # water height giving at least `particles`, found by bisection
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        body, drops = _sloshing_lattice(s, radius, mid)
        if body.shape[0] + drops.shape[0] >= particles:
            hi = mid
        else:
            lo = mid
    body, drops = _sloshing_lattice(s, radius, hi)
    keep = particles - drops.shape[0]  # the few extra particles go from the top of the water
    body = body[np.sort(np.argsort(body[:, 1], kind="stable")[:keep])]
    return np.concatenate([body, drops]).astype(np.float32), s


def _sloshing_lattice(s: float, radius: float, fill: float) -> tuple[np.ndarray, np.ndarray]:
    n = int(math.ceil(radius / s)) + 1
    g = (np.arange(-n, n + 1) + 0.5) * s
    gy = (np.arange(int(1.6 * fill / s)) + 0.5) * s
    x, y, z = np.meshgrid(g, gy, g, indexing="ij")
    x, y, z = x.ravel(), y.ravel(), z.ravel()
    surface = fill + 0.25 * fill * (x / radius) + 0.006 * np.sin(x * 90.0) * np.cos(z * 70.0)
    keep = (x * x + z * z <= radius * radius) & (y <= surface)
    body = np.stack([x[keep], y[keep], z[keep]], axis=1)
    drops = []
    for c in ((0.02, 0.144, 0.01), (-0.015, 0.13, -0.02), (0.035, 0.157, -0.005)):
        r = 2.2 * s
        m = int(math.ceil(r / s))
        o = np.arange(-m, m + 1) * s
        dx, dy, dz = np.meshgrid(o, o, o, indexing="ij")
        d = np.stack([dx.ravel(), dy.ravel(), dz.ravel()], axis=1)
        drops.append(d[(d * d).sum(1) <= r * r] + np.asarray(c))
    return body, np.concatenate(drops)


def bench_config(width: int, height: int) -> RenderConfig:
    """The kiosk's view: a glass about 0.4 m in front of the camera."""
    cam = CameraConfig(position=(0.0, 0.16, 0.38), target=(0.0, 0.06, 0.0), fov=38.0)
    return replace(RenderConfig(), width=width, height=height, camera=cam, absorption=(2.0, 0.6, 0.4))


def reference_config(rc: RenderConfig, fine_volume: bool = False) -> RenderConfig:
    """The same render with a fine march and many bisection steps (and, with fine_volume, on a
    grid of half the voxel size)."""
    return replace(rc, step=0.1, bisection=24, voxel=rc.voxel * (0.5 if fine_volume else 1.0))


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return float("inf") if mse == 0.0 else 10.0 * math.log10(255.0 ** 2 / mse)


def bench_rows(sizes=((640, 360), (1280, 720)), particles: int = 10000, frames: int = 20,
               reference: bool = True) -> list[dict]:
    """One row per image size: median ms per frame, volume build and ray cast separately (wall
    clock), the process's CPU ms per frame (shows how much of the machine it got), and the PSNR
    of the fast render against the reference render of the same frame: `psnr_db` with the same
    density grid (fine march, many bisection steps), `psnr_fine_grid_db` also with half the
    voxel size."""
    from render.renderer import Renderer
    from sim import backend

    pos, spacing = sloshing_glass(particles)
    rows = []
    for w, h in sizes:
        rc = bench_config(w, h)
        r = Renderer(rc, spacing)
        img = r.frame(pos, GLASS)
        total, cpu, vol, ray = [], [], [], []
        for _ in range(frames):
            c0 = time.process_time()
            t0 = time.perf_counter()
            img = r.frame(pos, GLASS)
            total.append((time.perf_counter() - t0) * 1e3)
            cpu.append((time.process_time() - c0) * 1e3)
            vol.append(r.timings["ms_volume"])
            ray.append(r.timings["ms_raycast"])
        row = {"width": w, "height": h, "particles": int(pos.shape[0]),
               "ms_per_frame": round(float(np.median(total)), 2),
               "ms_volume": round(float(np.median(vol)), 2),
               "ms_raycast": round(float(np.median(ray)), 2),
               "ms_per_frame_min": round(float(np.min(total)), 2),
               "cpu_ms_per_frame": round(float(np.median(cpu)), 2),
               "frames": frames, "backend": backend.backend()}
        if reference:
            for key, fine in (("psnr_db", False), ("psnr_fine_grid_db", True)):
                ref = Renderer(reference_config(rc, fine), spacing, tiles=False)
                t0 = time.perf_counter()
                ref_img = ref.frame(pos, GLASS)
                if not fine:
                    row["ms_reference"] = round((time.perf_counter() - t0) * 1e3, 1)
                row[key] = round(psnr(img, ref_img), 2)
        rows.append(row)
    return rows
