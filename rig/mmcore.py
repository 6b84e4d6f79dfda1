"""``rig=mmcore``: the device protocols through Micro-Manager (pymmcore-plus).

A user's Micro-Manager configuration file (``config_file``) names the devices;
:class:`MMCoreSpec` gives their labels: the camera, a Z stage used as the focus
drive, the manipulator's XY and Z stages, the object platform's XY stage, and a
DA (signal) device that drives the gripper's piezo amplifier (its output in
volts times ``amplifier_gain`` is the amplifier's output: a PI E-503 has a gain
of 10, so 0-10 V in give the 0-100 V of the paper).

Without a configuration file the backend loads the demo devices of the
``mm-test-adapters`` package (offline): ``DCam`` as the camera, ``DStage`` as
focus and as manipulator Z, two ``DXYStage`` as manipulator XY and platform,
and ``D-DA`` as the amplifier input. Everything then runs through MMCore for
real. What the demo devices cannot show, and how the backend stands in:

* The demo camera draws its own test pattern ("Fluorescent Beads" blurs with
  the focus stage's Z): it sees neither the gripper nor the platform, so a grasp
  trial on demo devices ends in a classified failure (no tips' planes in the
  focus curve), never a success; what it tests is the device traffic and that
  the rig is left safe.
* MMCore has no speed command for stages: the 3 mm/s limit is checked by the
  protocol, and the speed is sent only where the configuration names a speed
  property (``stage_speed_property``, in mm/s times ``stage_speed_scale``).
* MMCore has no constant-velocity mode: the platform's velocity is emulated by
  position steps at every clock tick (10 Hz in the procedure).
* The reference plane of the flexible arms cannot be sensed: it is the
  calibrated ``z_reference_um`` (stage coordinates), below which Z commands are
  refused.
* A camera that digitises fewer bits than its pixel type (12 bits in uint16)
  has its levels shifted to the top of the type (``v << 4``), so its full scale
  is the type's, as the focus measures and the detector assume (to 4095 * 16 /
  65535 = 0.99977 of it). Read on the type's range, a 12-bit frame's beads would be
  a few 8-bit levels deep and the detector would find none.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from workbench import constants as K
from workbench.rig.errors import DeviceError, DeviceTimeout, RigError
from workbench.rig.protocols import (
    AxisRange,
    Camera,
    Clock,
    FocusDrive,
    GripperAmplifier,
    JawModel,
    Platform,
    Rig,
    XYZStage,
)

__all__ = ["DEMO_DEVICES", "MMCoreSpec", "make_mmcore_rig"]

#: Demo devices loaded when no configuration file is given: label -> (adapter, device).
DEMO_DEVICES = {
    "Camera": ("DemoCamera", "DCam"),
    "Focus": ("DemoCamera", "DStage"),
    "ManipXY": ("DemoCamera", "DXYStage"),
    "ManipZ": ("DemoCamera", "DStage"),
    "PlatformXY": ("DemoCamera", "DXYStage"),
    "Amplifier": ("DemoCamera", "D-DA"),
}


@dataclass(frozen=True)
class MMCoreSpec:
    """Which Micro-Manager devices play which part, and their calibration."""

    config_file: str | None = None
    adapter_path: str | None = None
    camera: str = "Camera"
    focus: str = "Focus"
    stage_xy: str = "ManipXY"
    stage_z: str = "ManipZ"
    platform_xy: str = "PlatformXY"
    amplifier: str = "Amplifier"
    amplifier_property: str = "Voltage"
    amplifier_gain: float = 10.0
    pixel_um: tuple[float, float] = K.PIXEL_UM
    stage_travel_um: tuple[float, float, float, float, float, float] = (
        -15_000.0,
        15_000.0,
        -15_000.0,
        15_000.0,
        -1_000.0,
        15_000.0,
    )
    platform_travel_um: tuple[float, float] = (-15_000.0, 15_000.0)
    focus_travel_um: tuple[float, float] = (-1_000.0, 5_000.0)
    z_reference_um: float = 0.0
    stage_speed_property: str | None = None
    stage_speed_scale: float = 1.0
    camera_mode: str | None = "Fluorescent Beads"
    exposure_ms: float = 10.0
    timeout_s: float = 10.0
    clock: str = "wall"
    safe_raise_um: float = 200.0
    jaws: JawModel = field(default_factory=JawModel)


def _call(what: str, fn: Callable[..., Any], *args: Any) -> Any:
    """Call MMCore, turning its errors into the rig's."""
    try:
        return fn(*args)
    except RuntimeError as exc:
        text = str(exc)
        if "timed out" in text.lower() or "timeout" in text.lower():
            raise DeviceTimeout(f"{what}: {text}") from exc
        raise DeviceError(f"{what}: {text}") from exc


class MMClock(Clock):
    """Wall time (``mode='wall'``) or a virtual time that does not sleep (``'virtual'``, for tests).

    Devices that emulate motion in software (the platform) register a tick
    callback run after every sleep.
    """

    def __init__(self, mode: str = "wall") -> None:
        if mode not in ("wall", "virtual"):
            raise RigError(f"clock mode {mode!r}; expected 'wall' or 'virtual'")
        self.mode = mode
        self._t0 = time.monotonic()
        self._virtual = 0.0
        self.ticks: list[Callable[[], None]] = []

    def _do_now_s(self) -> float:
        return self._virtual if self.mode == "virtual" else time.monotonic() - self._t0

    def _do_sleep_s(self, duration_s: float) -> None:
        if self.mode == "virtual":
            self._virtual += duration_s
        else:
            time.sleep(duration_s)
        for tick in self.ticks:
            tick()


class MMCamera(Camera):
    """The core's camera."""

    def __init__(self, core: Any, label: str, pixel_um: tuple[float, float]) -> None:
        self.core, self.label = core, label
        self.pixel_um = (float(pixel_um[0]), float(pixel_um[1]))

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.core.getImageHeight()), int(self.core.getImageWidth())

    def _do_snap(self) -> np.ndarray:
        _call("snap", self.core.snapImage)
        frame = np.asarray(_call("get image", self.core.getImage))
        return to_type_full_scale(frame, int(_call("bit depth", self.core.getImageBitDepth)))

    def _do_get_exposure_ms(self) -> float:
        return float(self.core.getExposure())

    def _do_set_exposure_ms(self, exposure_ms: float) -> None:
        _call("set exposure", self.core.setExposure, self.label, exposure_ms)


def to_type_full_scale(frame: np.ndarray, bit_depth: int) -> np.ndarray:
    """An unsigned frame of ``bit_depth``-bit levels shifted to the top of its type (``v << (bits - b)``).

    A frame already using its type's bits, or of another type, is returned as it is.
    """
    if not np.issubdtype(frame.dtype, np.unsignedinteger):
        return frame
    shift = np.iinfo(frame.dtype).bits - int(bit_depth)
    if not 0 < shift < np.iinfo(frame.dtype).bits:
        return frame
    return np.left_shift(frame, shift, dtype=frame.dtype)


def _wait(core: Any, label: str, timeout_s: float, clock: MMClock) -> None:
    t_end = time.monotonic() + timeout_s
    while _call(f"{label} busy", core.deviceBusy, label):
        if time.monotonic() > t_end:
            raise DeviceTimeout(f"{label} still busy after {timeout_s} s")
        time.sleep(0.005)
    del clock


class MMStage(XYZStage):
    """The manipulator: an XY stage and a Z stage of the core."""

    def __init__(self, core: Any, spec: MMCoreSpec, clock: MMClock) -> None:
        x0, x1, y0, y1, z0, z1 = spec.stage_travel_um
        super().__init__(AxisRange(x0, x1), AxisRange(y0, y1), AxisRange(z0, z1), 1.0)
        self.core, self.spec, self.clock = core, spec, clock
        self._target: tuple[float, float, float] | None = None

    def _do_reference_plane_um(self) -> float:
        return self.spec.z_reference_um

    def _do_home(self) -> None:
        for label in (self.spec.stage_xy, self.spec.stage_z):
            try:
                self.core.home(label)
                self.core.waitForDevice(label)
            except RuntimeError:
                pass  # a stage without a homing command (the demo Z) keeps its position as known
        self._target = None

    def _do_position_um(self) -> tuple[float, float, float]:
        x, y = _call("xy position", self.core.getXYPosition, self.spec.stage_xy)
        z = _call("z position", self.core.getPosition, self.spec.stage_z)
        return float(x), float(y), float(z)

    def _do_target_um(self) -> tuple[float, float, float]:
        if self._target is not None and self._do_is_moving():
            return self._target
        return self.position_um()

    def _do_move_to_um(self, x_um: float, y_um: float, z_um: float) -> None:
        cx, cy, cz = self._do_position_um()
        self._target = (x_um, y_um, z_um)
        if (x_um, y_um) != (cx, cy):
            _call("xy move", self.core.setXYPosition, self.spec.stage_xy, x_um, y_um)
        if z_um != cz:
            _call("z move", self.core.setPosition, self.spec.stage_z, z_um)

    def _do_is_moving(self) -> bool:
        return bool(
            _call("busy", self.core.deviceBusy, self.spec.stage_xy)
            or _call("busy", self.core.deviceBusy, self.spec.stage_z)
        )

    def _do_wait(self, timeout_s: float) -> None:
        _wait(self.core, self.spec.stage_xy, timeout_s, self.clock)
        _wait(self.core, self.spec.stage_z, timeout_s, self.clock)

    def _do_stop(self) -> None:
        for label in (self.spec.stage_xy, self.spec.stage_z):
            _call("stop", self.core.stop, label)
        self._target = None

    def _do_set_speed_mm_s(self, speed_mm_s: float) -> None:
        prop = self.spec.stage_speed_property
        if prop:
            value = speed_mm_s * self.spec.stage_speed_scale
            for label in (self.spec.stage_xy, self.spec.stage_z):
                if self.core.hasProperty(label, prop):
                    _call("speed", self.core.setProperty, label, prop, value)


class MMPlatform(Platform):
    """The object platform's XY stage; constant velocity emulated by steps at each clock tick."""

    def __init__(self, core: Any, spec: MMCoreSpec, clock: MMClock) -> None:
        lo, hi = spec.platform_travel_um
        super().__init__(AxisRange(lo, hi), AxisRange(lo, hi))
        self.core, self.label, self.clock = core, spec.platform_xy, clock
        self._v = (0.0, 0.0)
        self._base: tuple[float, float, float] | None = None
        clock.ticks.append(self._tick)

    def _do_position_um(self) -> tuple[float, float]:
        x, y = _call("platform position", self.core.getXYPosition, self.label)
        return float(x), float(y)

    def _do_velocity_mm_s(self) -> tuple[float, float]:
        return self._v

    def _do_set_velocity_mm_s(self, vx_mm_s: float, vy_mm_s: float) -> None:
        x, y = self._do_position_um()
        self._base = (x, y, self.clock.now_s())
        self._v = (vx_mm_s, vy_mm_s)

    def _tick(self) -> None:
        if self._base is None or self._v == (0.0, 0.0):
            return
        x0, y0, t0 = self._base
        dt = self.clock.now_s() - t0
        x, y = x0 + self._v[0] * 1000.0 * dt, y0 + self._v[1] * 1000.0 * dt
        lo, hi = self.travel["x"].low_um, self.travel["x"].high_um
        if not (lo <= x <= hi and lo <= y <= hi):
            x, y = min(max(x, lo), hi), min(max(y, lo), hi)
            self._v = (0.0, 0.0)
        _call("platform step", self.core.setXYPosition, self.label, x, y)
        _call("platform step", self.core.waitForDevice, self.label)

    def _do_move_to_um(self, x_um: float, y_um: float) -> None:
        self._v, self._base = (0.0, 0.0), None
        _call("platform move", self.core.setXYPosition, self.label, x_um, y_um)
        self.core.waitForDevice(self.label)

    def _do_stop(self) -> None:
        self._v, self._base = (0.0, 0.0), None
        _call("platform stop", self.core.stop, self.label)


class MMFocusDrive(FocusDrive):
    """The core's focus (a Z stage); whole motor steps of 22.2 / 200 um."""

    def __init__(self, core: Any, spec: MMCoreSpec, clock: MMClock) -> None:
        super().__init__(AxisRange(*spec.focus_travel_um))
        self.core, self.label, self.clock = core, spec.focus, clock

    def _do_position_um(self) -> float:
        return float(_call("focus position", self.core.getPosition, self.label))

    def _do_move_to_um(self, z_um: float) -> None:
        step = self.um_per_rev / self.steps_per_rev
        _call("focus move", self.core.setPosition, self.label, round(z_um / step) * step)

    def _do_is_moving(self) -> bool:
        return bool(_call("focus busy", self.core.deviceBusy, self.label))

    def _do_wait(self, timeout_s: float) -> None:
        _wait(self.core, self.label, timeout_s, self.clock)


class MMGripper(GripperAmplifier):
    """A DA device driving the piezo amplifier: DA volts x ``amplifier_gain`` = amplifier volts."""

    def __init__(self, core: Any, spec: MMCoreSpec) -> None:
        super().__init__(spec.jaws)
        self.core, self.spec = core, spec

    def _do_set_voltage_v(self, voltage_v: float) -> None:
        s = self.spec
        _call(
            "amplifier",
            self.core.setProperty,
            s.amplifier,
            s.amplifier_property,
            voltage_v / s.amplifier_gain,
        )

    def _do_voltage_v(self) -> float:
        s = self.spec
        return (
            float(_call("amplifier", self.core.getProperty, s.amplifier, s.amplifier_property))
            * s.amplifier_gain
        )


def load_core(spec: MMCoreSpec) -> Any:
    """A :class:`pymmcore_plus.CMMCorePlus` with the configured (or demo) devices loaded and initialised.

    Raises
    ------
    RigError
        pymmcore-plus missing, no adapter path for the demo devices, or a device that does not load.
    """
    root = logging.getLogger()
    level = root.level
    try:
        from pymmcore_plus import CMMCorePlus
    except ImportError as exc:  # pragma: no cover - the mmcore extra is not installed
        raise RigError("rig=mmcore needs pymmcore-plus: pip install 'micromanip-workbench[mmcore]'") from exc
    finally:
        # importing pymmcore-plus sets the root logger to DEBUG, which floods the run's log
        root.setLevel(level)
        logging.getLogger("pymmcore-plus").setLevel(logging.WARNING)
    core = CMMCorePlus()
    path = spec.adapter_path
    if path is None and spec.config_file is None:
        try:
            import mm_test_adapters
        except ImportError as exc:
            raise RigError("the demo devices need the mm-test-adapters package (the mmcore extra)") from exc
        path = mm_test_adapters.device_adapter_path()
    if path is not None:
        core.setDeviceAdapterSearchPaths([str(path)])
    try:
        if spec.config_file is not None:
            core.loadSystemConfiguration(str(spec.config_file))
        else:
            for label, (adapter, device) in DEMO_DEVICES.items():
                core.loadDevice(label, adapter, device)
            core.initializeAllDevices()
        core.setCameraDevice(spec.camera)
        core.setFocusDevice(spec.focus)
        core.setTimeoutMs(int(spec.timeout_s * 1000))
        if spec.camera_mode and core.hasProperty(spec.camera, "Mode"):
            if spec.camera_mode in core.getAllowedPropertyValues(spec.camera, "Mode"):
                core.setProperty(spec.camera, "Mode", spec.camera_mode)
        core.setExposure(spec.exposure_ms)
    except RuntimeError as exc:
        raise RigError(f"Micro-Manager could not load the devices: {exc}") from exc
    return core


def make_mmcore_rig(spec: MMCoreSpec | None = None, core: Any | None = None) -> tuple[Rig, None]:
    """Build a rig on Micro-Manager (no truth to judge grips by, hence ``None``).

    Parameters
    ----------
    spec : MMCoreSpec, optional
        Device labels and calibration (demo devices by default).
    core : CMMCorePlus, optional
        An already loaded core to reuse (tests load the demo devices once).
    """
    spec = spec or MMCoreSpec()
    core = core if core is not None else load_core(spec)
    clock = MMClock(spec.clock)
    stage = MMStage(core, spec, clock)
    rig = Rig(
        camera=MMCamera(core, spec.camera, spec.pixel_um),
        stage=stage,
        platform=MMPlatform(core, spec, clock),
        focus=MMFocusDrive(core, spec, clock),
        gripper=MMGripper(core, spec),
        clock=clock,
        safe_raise_um=spec.safe_raise_um,
        safe_z_um=spec.z_reference_um + spec.safe_raise_um,
        safe_voltage_v=0.0,
    )
    return rig, None
