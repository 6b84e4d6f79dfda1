"""The Hydra application behind ``workbench experiment=NAME [overrides]`` (see :mod:`workbench.cli`).

Importing this module registers every config schema (:func:`workbench.config.register_configs`),
which imports the whole library; :mod:`workbench.cli` imports it only to run an experiment.
A run writes into its Hydra run directory: ``config.yaml`` as resolved, the
experiment's tables and figures, and ``run.json`` (commit, versions, seed, wall
time, measured SNR). On bad input it prints one line ``workbench: error: ...``
to stderr, exits with status 2 and leaves no output of the failed run. That
holds for Hydra's and OmegaConf's own errors too (an unknown config option, a
mistyped key, a value of the wrong type, a missing mandatory value, an override
that does not parse): their several-line reports are folded into one line, and a
misspelled key, group or option gets the nearest real names ("did you mean").
With ``HYDRA_FULL_ERROR=1`` set, Hydra's full report and traceback are kept.
In a multirun a failed job leaves no directory and the sweep's other jobs run
to their end; the sweep then exits 2 after Hydra's line naming the failed job
(and when every job failed, no sweep directory is left either).
"""

from __future__ import annotations

import difflib
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any, NoReturn

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import ConfigCompositionException, HydraException, OverrideParseException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException

from workbench import __version__
from workbench.config import non_finite_value, register_configs
from workbench.errors import ConfigError, WorkbenchError
from workbench.experiments import get_experiment
from workbench.io.results import STAGING, RunOutput
from workbench.runinfo import PROJECT_ROOT, git_commit, versions

CONFIG_DIR = str(PROJECT_ROOT / "configs")
EXIT_BAD_INPUT = 2

#: Version of the layout of run directories (run.json keys, table columns); the report
#: builder skips runs of another version.
RESULTS_SCHEMA = 1

register_configs()


def _remove_failed_run(run_dir: Path, out: RunOutput | None) -> None:
    """Discard a failed run's staging folder, and the run directory if it holds nothing else of value."""
    if out is not None:
        out.abort()
    if not run_dir.exists():
        return
    leftovers = {p.name for p in run_dir.iterdir()} - {".hydra", STAGING}
    leftovers = {n for n in leftovers if not n.endswith(".log")}
    if not leftovers:
        shutil.rmtree(run_dir, ignore_errors=True)


def run_experiment(cfg: DictConfig, run_dir: Path) -> dict[str, Any]:
    """Run the configured experiment into ``run_dir``; return what went into ``run.json``."""
    start = time.perf_counter()
    out = RunOutput(run_dir)
    try:
        bad = non_finite_value(cfg)
        if bad:
            raise ConfigError(f"config value {bad} is not a finite number")
        run = get_experiment(cfg.experiment.name)
        extra = run(cfg, out)
        (out.path("config.yaml")).write_text(OmegaConf.to_yaml(cfg, resolve=True), encoding="utf-8")
        info: dict[str, Any] = {
            "results_schema": RESULTS_SCHEMA,
            "experiment": cfg.experiment.name,
            "workbench_version": __version__,
            "commit": git_commit(),
            "versions": versions(),
            "seed": int(cfg.seed),
            "overrides": list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else [],
            "outputs": sorted([*out.written, "run.json"]),
        }
        info.update(extra)
        info["wall_s"] = round(time.perf_counter() - start, 4)
        out.write_json("run.json", info)
        out.commit()
    except BaseException:
        _remove_failed_run(run_dir, out)
        raise
    return info


class JobFailedError(WorkbenchError):
    """One job of a multirun met bad input: the one line to print, and the sweep's directory."""

    def __init__(self, message: str, sweep_dir: str) -> None:
        super().__init__(message, sweep_dir)  # both in args, so the error pickles back from a worker
        self.message, self.sweep_dir = message, sweep_dir

    def __str__(self) -> str:
        return self.message


def _remove_empty_sweep(sweep_dir: str) -> None:
    """Remove a sweep's directory when all it holds is Hydra's ``multirun.yaml`` (every job failed)."""
    sweep = Path(sweep_dir)
    if sweep.is_dir() and [p.name for p in sweep.iterdir()] == ["multirun.yaml"]:
        (sweep / "multirun.yaml").unlink()
        sweep.rmdir()


def _fail(message: str) -> None:
    """End the run on bad input: one line and exit 2; in a multirun, raise :class:`JobFailedError`.

    A job of a sweep raises rather than exits: Hydra records an exception as the job's
    result and runs the sweep's other jobs to their end, then raises the first failure,
    which :func:`main` prints. An exit from a job would pass through Hydra and make the
    joblib launcher kill the jobs still running, leaving their directories half made.
    """
    if HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN:
        raise JobFailedError(message, str(HydraConfig.get().sweep.dir))
    _exit_bad_input(message)


def _exit_bad_input(message: str) -> NoReturn:
    """Print ``workbench: error: message`` to stderr and exit with status 2."""
    print(f"workbench: error: {message}", file=sys.stderr)
    sys.exit(EXIT_BAD_INPUT)


@hydra.main(config_path=CONFIG_DIR, config_name="config", version_base="1.3")
def _hydra_main(cfg: DictConfig) -> None:
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        run_experiment(cfg, run_dir)
    except WorkbenchError as exc:
        _fail(str(exc))
    except (HydraException, OmegaConfBaseException) as exc:  # e.g. a mandatory value left missing
        _fail(config_error_line(exc))
    print(f"outputs in {run_dir}")


def config_error_line(exc: BaseException) -> str:
    """Hydra's or OmegaConf's several-line error report as one line.

    The report of ``exc`` and, when it adds something, that of the OmegaConf error
    that caused it (in parentheses), each folded by :func:`_fold_report`; an override
    that does not parse is named. A key the config does not have, or an option a
    group does not have, gets the nearest real names (``did you mean``) and the names
    there are, instead of Hydra's advice to append the key with ``+``.

    Examples
    --------
    >>> from omegaconf import OmegaConf
    >>> try:
    ...     OmegaConf.create({"noise": 1, "seed": 0}, flags={"struct": True}).nosie
    ... except Exception as exc:
    ...     print(config_error_line(exc))
    unknown key 'nosie' (did you mean noise?); the keys there: noise, seed
    """
    unknown = _unknown_key_line(exc)
    if unknown is not None:
        return unknown
    pieces = [_suggest_option(_fold_report(str(exc)))]
    cause = exc.__cause__
    if isinstance(cause, OmegaConfBaseException) and str(cause) not in str(exc):
        pieces.append(_fold_report(str(cause)))
    if isinstance(exc, OverrideParseException) and exc.override not in pieces[0]:
        pieces[0] = f"override {exc.override!r} does not parse: {pieces[0]}"
    return " (".join(pieces) + ")" * (len(pieces) - 1)


#: The config groups a top-level key may be mistyped for, beside the config's own keys.
_GROUP_DIRS = ("dataset", "experiment", "focus", "noise", "rig", "tracker", "hydra/launcher")


def did_you_mean(name: str, known: list[str]) -> str:
    """``" (did you mean A or B?)"`` for the names of ``known`` nearest ``name`` ("" for none).

    Examples
    --------
    >>> did_you_mean("nosie", ["dataset", "noise", "seed"])
    ' (did you mean noise?)'
    """
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.75)
    return f" (did you mean {' or '.join(close)}?)" if close else ""


def _unknown_key_line(exc: BaseException) -> str | None:
    """The one line for a key the config does not have (None for any other error).

    Hydra raises :class:`ConfigCompositionException` ("Could not override 'K'") from
    OmegaConf's :class:`ConfigAttributeError` (or :class:`ConfigKeyError`), whose
    ``parent_node`` holds the keys there are.
    """
    cause = exc.__cause__ if isinstance(exc, ConfigCompositionException) else exc
    if not isinstance(cause, ConfigKeyError | ConfigAttributeError) or cause.parent_node is None:
        return None
    full_key = str(cause.full_key or cause.key or "")
    if not full_key:
        return None
    last = full_key.split("/", 1)[0].rsplit(".", 1)[-1]  # "nosie/x": a group named wrongly
    keys = sorted(str(k) for k in cause.parent_node.keys() if str(k) != "hydra")
    candidates = list(keys)
    if "." not in full_key:  # a top-level name may be a mistyped config group
        candidates += [g for g in _GROUP_DIRS if g not in keys]
    where = full_key.rsplit(".", 1)[0] if "." in full_key else ""
    there = f"the keys of {where}" if where else "the keys there"
    return f"unknown key {full_key!r}{did_you_mean(last, candidates)}; {there}: {', '.join(keys)}"


def _suggest_option(folded: str) -> str:
    """Hydra's folded "Could not find 'group/option'; Available options ..." with "did you mean"."""
    marker = "Available options in "
    head, sep, tail = folded.partition(marker)
    if not sep or "Could not find '" not in head:
        return folded
    wanted = head.split("Could not find '", 1)[1].split("'", 1)[0].rsplit("/", 1)[-1]
    options = [o.strip() for o in tail.split(":", 1)[-1].split(",")]
    hint = did_you_mean(wanted, options)
    return f"{head.rstrip('; ')}{hint}; {marker}{tail}" if hint else folded


def _fold_report(text: str) -> str:
    """One error report as one line.

    ``full_key: K`` becomes a ``K: `` prefix (or replaces the key's last part where
    the message ends with it, as OmegaConf's ``Missing mandatory value: path`` does),
    a list of available options is joined by commas (without the structured-config
    ``*_schema`` nodes, which are not options to choose), and the config search path
    and the ``object_type`` and ``reference_type`` lines, which say nothing about
    what was wrong, are dropped.
    """
    key, lines, options = None, [], None
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith(("object_type=", "reference_type=", "See https://hydra.cc")):
            continue
        if line.startswith("Config search path:"):
            break
        if line.startswith("full_key:"):
            key = line.removeprefix("full_key:").strip()
        elif line.startswith("Available options in"):
            options = []
            lines.append(line.rstrip(":") + ":")
        elif options is not None:
            if not line.endswith("_schema"):
                options.append(line)
        else:
            lines.append(line)
    folded = lines[0] if lines else ""
    for more in lines[1:]:
        folded += (" " if folded.endswith(".") else "; ") + more
    if options is not None:
        folded = f"{folded} {', '.join(options)}"
    if key and key not in folded:
        last = key.rsplit(".", 1)[-1]
        if folded.endswith(f": {last}"):  # the message names the key by its last part only
            folded = folded.removesuffix(last) + key
        else:
            folded = f"{key}: {folded}"
    return folded


def main() -> None:
    """Run Hydra's command line: its own errors, like the workbench's, as one line and exit 2."""
    if os.environ.get("HYDRA_FULL_ERROR"):
        _hydra_main()  # the user asked for Hydra's full report
        return
    # With HYDRA_FULL_ERROR set, Hydra re-raises instead of printing its report and exiting 1.
    os.environ["HYDRA_FULL_ERROR"] = "1"
    try:
        _hydra_main()
    except JobFailedError as exc:  # a job of a sweep; Hydra has printed which, the others have run
        _remove_empty_sweep(exc.sweep_dir)
        _exit_bad_input(str(exc))
    except (HydraException, OmegaConfBaseException) as exc:
        _exit_bad_input(config_error_line(exc))
    finally:
        del os.environ["HYDRA_FULL_ERROR"]


if __name__ == "__main__":
    main()
