"""The one place that initialises Taichi.

Backend order: CUDA, then Vulkan on a real GPU, then the CPU. `WATERDROP_BACKEND`
(cuda | vulkan | cpu) overrides. `ti.gpu` is never used: on a machine without CUDA it may
pick Mesa's software Vulkan, which is several times slower than `ti.cpu`.
"""

from __future__ import annotations

import contextlib
import io
import os

# Quiet and offline; must be set before taichi is imported.
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")
os.environ.setdefault("TI_LOG_LEVEL", "warn")
os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

_state: dict = {"backend": None, "device": None}


def _has_nvidia() -> bool:
    return os.path.exists("/dev/nvidia0") or os.path.exists("/proc/driver/nvidia/version")


def _vulkan_is_real_gpu() -> bool:
    """True when a Vulkan device exists and it is not a software rasteriser (llvmpipe, lavapipe)."""
    try:
        import subprocess

        out = subprocess.run(["vulkaninfo", "--summary"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return False
    text = out.stdout.lower()
    if "devicetype" not in text:
        return False
    return "physical_device_type_discrete_gpu" in text or "physical_device_type_integrated_gpu" in text


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "cpu"


def init(backend: str | None = None, *, deterministic: bool = False) -> str:
    """Initialise Taichi once; later calls return the backend already chosen.

    Returns "cuda", "vulkan" or "cpu".
    """
    if _state["backend"] is not None:
        return _state["backend"]
    import taichi as ti

    wanted = (backend or os.environ.get("WATERDROP_BACKEND", "")).strip().lower() or None
    if wanted not in (None, "cuda", "vulkan", "cpu"):
        raise ValueError(f"unknown backend {wanted!r} (use cuda, vulkan or cpu)")
    order = [wanted] if wanted else ["cuda", "vulkan", "cpu"]
    cache = os.environ.get("WATERDROP_TI_CACHE", os.path.expanduser("~/.cache/taichi"))
    common = dict(
        default_fp=ti.f32,
        offline_cache=True,
        offline_cache_file_path=cache,
        random_seed=0,
    )
    for name in order:
        if name == "cuda" and not wanted and not _has_nvidia():
            continue
        if name == "vulkan" and not wanted and not _vulkan_is_real_gpu():
            continue
        arch = {"cuda": ti.cuda, "vulkan": ti.vulkan, "cpu": ti.cpu}[name]
        try:
            # ti.init prints a banner on stdout; stdout belongs to --json output.
            with contextlib.redirect_stdout(io.StringIO()):
                if name == "cpu":
                    ti.init(arch=ti.cpu, cpu_max_num_threads=os.cpu_count() or 2, **common)
                else:
                    ti.init(arch=arch, **common)
        except Exception:  # noqa: BLE001 - fall through to the next backend
            if wanted:
                raise
            continue
        got = ti.lang.impl.current_cfg().arch
        if got != arch:  # taichi fell back on its own
            if wanted:
                raise RuntimeError(f"backend {name} is not available here")
            continue
        _state["backend"] = name
        _state["device"] = _cpu_name() if name == "cpu" else _gpu_name(name)
        return name
    raise RuntimeError("no Taichi backend could be initialised")


def _gpu_name(name: str) -> str:
    if name == "cuda":
        try:
            import subprocess

            out = subprocess.run(
                ["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
                capture_output=True, text=True, timeout=10,
            )
            if out.returncode == 0 and out.stdout.strip():
                return out.stdout.strip().splitlines()[0]
        except (OSError, subprocess.SubprocessError):
            pass
    return name


def backend() -> str | None:
    """The backend chosen by `init`, or None before it ran."""
    return _state["backend"]


def device() -> str:
    return _state["device"] or "none"


def is_gpu() -> bool:
    return _state["backend"] in ("cuda", "vulkan")
