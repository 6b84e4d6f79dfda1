"""Shared fixtures: the command line run in-process, small deterministic images, the default stack."""

from __future__ import annotations

import io
import logging
import os
import subprocess
import sys
import traceback
from collections.abc import Callable, Mapping
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from workbench.synth import default_scene, synth_focus_stack


@pytest.fixture(scope="session")
def fresh_python() -> Callable[[str], str]:
    """Run ``code`` in a new interpreter (``python -c``), failing on a non-zero exit; return its stdout."""

    def run(code: str) -> str:
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout

    return run


@dataclass(frozen=True)
class CliRun:
    """What one run of the command line gave, as :class:`subprocess.CompletedProcess` names it."""

    args: list[str]
    returncode: int
    stdout: str
    stderr: str


def _exit_status(code: object, stderr: io.StringIO) -> int:
    """The status a process ending with ``sys.exit(code)`` returns (a message goes to stderr, status 1)."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code
    print(code, file=stderr)
    return 1


def run_cli(*args: str, cwd: str | Path | None = None, env: Mapping[str, str] | None = None) -> CliRun:
    """Run ``workbench ARGS`` in this process, as ``python -m workbench ARGS`` would in ``cwd`` with ``env``.

    The console entry (:func:`workbench.cli.main`) runs with stdout and stderr captured; its
    exit status is that of ``sys.exit`` (an uncaught exception: its traceback on stderr,
    status 1). Afterwards the working directory, the environment, ``sys.argv``, the root
    logger (which Hydra configures for the run) and Hydra's global state (its singletons,
    through :meth:`hydra.core.singleton.Singleton.set_state`, and
    :meth:`GlobalHydra.clear <hydra.core.global_hydra.GlobalHydra.clear>`) are as before.
    Output written straight to the file descriptors (a launcher's worker processes) is not
    captured.
    """
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.singleton import Singleton

    import workbench.app  # noqa: F401  (its schemas are in Hydra's config store before the snapshot)
    from workbench.cli import main

    state = Singleton.get_state()
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    saved_env, saved_argv, saved_cwd = dict(os.environ), sys.argv[:], os.getcwd()
    out, err = io.StringIO(), io.StringIO()
    status = 0
    try:
        if env is not None:
            os.environ.clear()
            os.environ.update(env)
        if cwd is not None:
            os.chdir(cwd)
        with redirect_stdout(out), redirect_stderr(err):
            try:
                main([str(a) for a in args])
            except SystemExit as exc:
                status = _exit_status(exc.code, err)
            except Exception:
                traceback.print_exc()
                status = 1
    finally:
        os.chdir(saved_cwd)
        os.environ.clear()
        os.environ.update(saved_env)
        sys.argv = saved_argv
        for handler in root.handlers:
            if handler not in handlers:
                handler.close()
        root.handlers[:] = handlers
        root.setLevel(level)
        Singleton.set_state(state)
        GlobalHydra.instance().clear()
    return CliRun([str(a) for a in args], status, out.getvalue(), err.getvalue())


@pytest.fixture(scope="session")
def cli() -> Callable[..., CliRun]:
    """``cli(*args, cwd=None, env=None)``: the command line run in this process (:func:`run_cli`)."""
    return run_cli


@pytest.fixture(scope="session")
def default_stack():
    """The default synthetic focus stack (Figure 4 geometry, seed 0), noise-free, uint8."""
    scene = default_scene(np.random.default_rng([0, 0]))
    return synth_focus_stack(scene)


def _textured_image(
    shape: tuple[int, int], *, seed: int, scales_px: tuple[float, float], low: float = 0.0
) -> np.ndarray:
    """``0.5 + 0.3 sin(x / sx) cos(y / sy)`` with (sx, sy) = ``scales_px``, plus noise of std 0.1.

    Drawn from ``default_rng(seed)`` and clipped to [low, 1].
    """
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0 : shape[0], 0 : shape[1]]
    smooth = 0.5 + 0.3 * np.sin(x / scales_px[0]) * np.cos(y / scales_px[1])
    return np.clip(smooth + 0.1 * rng.standard_normal(shape), low, 1.0)


@pytest.fixture(scope="session")
def textured_image() -> Callable[..., np.ndarray]:
    """Factory of float test images in [0, 1]: a smooth pattern with noise, see ``_textured_image``."""
    return _textured_image


@pytest.fixture
def small_image(textured_image) -> np.ndarray:
    """A 16 x 24 float image in [0, 1] with structure at several scales."""
    return textured_image((16, 24), seed=42, scales_px=(3.0, 4.0))
