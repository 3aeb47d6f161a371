"""Scene files: TOML in app/scenes/, parsed with stdlib tomllib and checked before anything starts.

A scene file has these tables:
    [scene]    name, description, accepted_density_error, cpu_variant, extends
    [physics] [fluid] [container] [world]   -> sim.PhysicsConfig.from_scene
    [render] [camera] [environment]          -> render.RenderConfig.from_scene
    [gestures]                               -> gestures.interaction.ControlMapping.from_dict
    [kiosk]    attract mode, camera retry, slow motion, hint (read here)

`extends = "kiosk"` starts from another scene file and overrides it table by table (key by key;
arrays of tables such as [[fluid.box]] are replaced whole). `cpu_variant = "kiosk-cpu"` names the
scene used instead when no GPU backend is present.

Every error is a SceneError naming the file and the key; nothing here starts Taichi or MediaPipe.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from app.errors import UserError
from confcheck import Table, check_number

SCENE_DIR = Path(__file__).resolve().parent / "scenes"
REPO_ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENE = "kiosk"

TOP_TABLES = {"scene", "physics", "fluid", "container", "world", "render", "camera", "environment",
              "gestures", "kiosk"}
SCENE_KEYS = {"name", "description", "accepted_density_error", "cpu_variant", "extends"}
KIOSK_KEYS = {"attract_recording", "attract_after", "camera_retry", "camera_poll", "slow_motion",
              "min_slow_motion", "hint", "hud", "container_max_speed", "container_max_accel", "hands"}


class SceneError(UserError):
    """A scene file is missing, malformed or holds a bad value; the message names file and key."""


@dataclass
class KioskConfig:
    attract_recording: Path | None = None  # landmark recording replayed when nobody is there
    attract_after: float = 20.0  # seconds without a hand before attract mode starts
    camera_retry: float = 1.0  # seconds between attempts to reopen a lost camera
    camera_poll: float = 3.0  # seconds between looks for a camera that was not there at start
    slow_motion: float | None = None  # None = "auto" (measured); a number fixes the factor
    min_slow_motion: float = 0.1  # the automatic factor never goes below this
    hint: str = "wave to start, push to stop"
    hud: bool = True
    container_max_speed: float = 0.6  # m/s of simulated time
    container_max_accel: float = 3.0  # m/s^2: the walls ramp up instead of hammering the water
    hands: int = 2  # hands MediaPipe's landmarker looks for, where it is used (the fallback when
    #                 the kiosk's scheduled tracker cannot be built; app/wiring.make_tracker): 1
    #                 halves its cost but never looks for a second hand while one is tracked


@dataclass
class Scene:
    name: str
    path: Path
    data: dict  # the whole merged TOML document
    description: str = ""
    accepted_density_error: float = 0.05
    cpu_variant: str | None = None
    kiosk: KioskConfig = field(default_factory=KioskConfig)

    def physics(self):
        """sim.PhysicsConfig for this scene (pure Python; Taichi is not started)."""
        import sim

        try:
            return sim.PhysicsConfig.from_scene(self.data)
        except ValueError as e:
            raise SceneError(f"{self.path}: {e}") from None

    def render_config(self):
        try:
            from render import RenderConfig
        except ImportError:
            from render.config import RenderConfig
        try:
            return RenderConfig.from_scene(self.data, base_dir=str(self.path.parent))
        except ValueError as e:
            raise SceneError(f"{self.path}: {e}") from None

    def control_mapping(self):
        from gestures.interaction import ControlMapping

        try:
            return ControlMapping.from_dict(self.data.get("gestures", {}))
        except (ValueError, TypeError) as e:
            raise SceneError(f"{self.path}: gestures: {e}") from None


def available() -> list[str]:
    """Names of the bundled scenes."""
    return sorted(p.stem for p in SCENE_DIR.glob("*.toml"))


def resolve_path(spec: str) -> Path:
    """A scene name ("kiosk") or a path to a .toml file."""
    if spec.endswith(".toml") or "/" in spec:
        p = Path(spec)
        if not p.is_file():
            raise SceneError(f"{spec}: scene file not found")
        return p
    p = SCENE_DIR / f"{spec}.toml"
    if not p.is_file():
        raise SceneError(f"unknown scene {spec!r} (available: {', '.join(available())})")
    return p


def _read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: bad TOML: {e}") from None
    except OSError as e:
        raise SceneError(f"{path}: cannot read: {e.strerror}") from None


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _load_document(path: Path, chain: tuple[Path, ...] = ()) -> dict:
    if path.resolve() in chain:
        raise SceneError(f"{path}: scene.extends: circular ({' -> '.join(p.stem for p in chain)})")
    doc = _read_toml(path)
    sc = doc.get("scene", {})
    if not isinstance(sc, dict):
        raise SceneError(f"{path}: scene: expected a table")
    base = sc.get("extends")
    if base is None:
        return doc
    if not isinstance(base, str) or not base:
        raise SceneError(f"{path}: scene.extends: expected a scene name, got {base!r}")
    base_path = resolve_path(base) if "/" not in base else (path.parent / base)
    parent = _load_document(base_path, chain + (path.resolve(),))
    merged = _merge(parent, doc)
    # A variant never inherits its parent's variant pointer or identity.
    if "cpu_variant" not in sc:
        merged["scene"].pop("cpu_variant", None)
    merged["scene"].pop("extends", None)
    return merged


def _num(path: Path, key: str, v, lo: float, hi: float | None = None) -> float:
    return check_number(v, f"{path}: {key}", lo, hi, error=SceneError)


def _check_scene_table(path: Path, doc: dict, scene: Scene) -> None:
    for k in doc:
        if k not in TOP_TABLES:
            raise SceneError(f"{path}: {k}: unknown table (known: {', '.join(sorted(TOP_TABLES))})")
        if not isinstance(doc[k], dict):
            raise SceneError(f"{path}: {k}: expected a table")
    sc = doc.get("scene", {})
    for k in sc:
        if k not in SCENE_KEYS:
            raise SceneError(f"{path}: scene.{k}: unknown key (known: {', '.join(sorted(SCENE_KEYS))})")
    name = sc.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise SceneError(f"{path}: scene.name: expected a non-empty string, got {name!r}")
    scene.name = name
    desc = sc.get("description", "")
    if not isinstance(desc, str):
        raise SceneError(f"{path}: scene.description: expected a string")
    scene.description = desc
    if "accepted_density_error" in sc:
        scene.accepted_density_error = _num(path, "scene.accepted_density_error",
                                            sc["accepted_density_error"], 0.0, 1.0)
    var = sc.get("cpu_variant")
    if var is not None:
        if not isinstance(var, str) or not var:
            raise SceneError(f"{path}: scene.cpu_variant: expected a scene name, got {var!r}")
        if not (SCENE_DIR / f"{var}.toml").is_file() and not (path.parent / f"{var}.toml").is_file():
            raise SceneError(f"{path}: scene.cpu_variant: no scene named {var!r}")
        scene.cpu_variant = var


def _check_kiosk_table(path: Path, doc: dict, scene: Scene) -> None:
    t = Table(doc.get("kiosk", {}), f"{path}: kiosk", SceneError)
    t.known(KIOSK_KEYS)
    k = KioskConfig()
    if "attract_recording" in t:
        p = Path(t.text("attract_recording", "", empty=False))
        k.attract_recording = p if p.is_absolute() else REPO_ROOT / p  # bundled: relative to the project
    k.attract_after = t.number("attract_after", k.attract_after, 0.0)
    k.camera_retry = t.number("camera_retry", k.camera_retry, 0.05)
    k.camera_poll = t.number("camera_poll", k.camera_poll, 0.05)
    if t.data.get("slow_motion", "auto") != "auto":
        k.slow_motion = t.number("slow_motion", 1.0, 0.01, 1.0)
    k.min_slow_motion = t.number("min_slow_motion", k.min_slow_motion, 0.01, 1.0)
    k.hint = t.text("hint", k.hint)
    k.container_max_speed = t.number("container_max_speed", k.container_max_speed, 1e-3, 100.0)
    k.container_max_accel = t.number("container_max_accel", k.container_max_accel, 1e-3, 100.0)
    k.hands = t.integer("hands", k.hands, 1, 2)
    k.hud = t.flag("hud", k.hud)
    scene.kiosk = k


def load(spec: str = DEFAULT_SCENE, *, gpu: bool | None = None, check_parts: bool = True) -> Scene:
    """Load and check a scene by name or path.

    gpu: False picks the scene's cpu_variant (when it has one); None or True keeps the scene.
    check_parts: also run the physics / render / gestures parsers over their tables, so a bad
    key fails here, before any compile starts. Parts not importable yet are skipped.
    """
    path = resolve_path(spec)
    doc = _load_document(path)
    scene = Scene(name=path.stem, path=path, data=doc)
    _check_scene_table(path, doc, scene)
    if gpu is False and scene.cpu_variant:
        return load(scene.cpu_variant, gpu=None, check_parts=check_parts)
    _check_kiosk_table(path, doc, scene)
    if check_parts:
        scene.physics()
        for part in (scene.render_config, scene.control_mapping):
            try:
                part()
            except ImportError:
                pass  # that layer is not installed here; it is checked when it is used
    return scene
