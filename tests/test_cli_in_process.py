"""The tests' in-process command line (the ``cli`` fixture) leaves this process as it found it."""

from __future__ import annotations

import logging
import os
import sys

from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig


def test_a_run_in_process_gives_the_exit_status_and_restores_cwd_env_argv_logging_and_hydra(cli, tmp_path):
    cwd, env, argv = os.getcwd(), dict(os.environ), list(sys.argv)
    handlers = logging.getLogger().handlers[:]
    # the run fails inside the job, once Hydra has set its run-time config
    result = cli("focus.measures=[foobar]", cwd=tmp_path, env={**os.environ, "WORKBENCH_TEST_MARK": "1"})
    assert result.returncode == 2
    assert result.stderr.startswith("workbench: error: unknown focus measure 'foobar'")
    assert os.getcwd() == cwd and dict(os.environ) == env and sys.argv == argv
    assert logging.getLogger().handlers == handlers
    assert not GlobalHydra.instance().is_initialized() and not HydraConfig.initialized()
    assert list(tmp_path.iterdir()) == []  # the failed run's folders went, in the cwd it was given
    listed = cli("list")
    assert listed.returncode == 0 and "measures" in listed.stdout and listed.stderr == ""
