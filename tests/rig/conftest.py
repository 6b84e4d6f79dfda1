"""Rig fixtures: simulated rigs, and Micro-Manager's demo devices loaded once per session."""

from __future__ import annotations

import pytest
from rig_helpers import DEMO, HAVE_MMCORE, NO_MMCORE, mm_rig, sim_rig


@pytest.fixture(scope="session")
def mm_core():
    """A CMMCorePlus with the demo devices, closed at the end of the session."""
    if not HAVE_MMCORE:
        pytest.skip(NO_MMCORE)
    from workbench.rig.mmcore import MMCoreSpec, close_core, load_core

    core = load_core(MMCoreSpec(**DEMO))
    yield core
    close_core(core)


@pytest.fixture(params=["sim", "mmcore"])
def any_rig(request):
    """The same protocols on each backend (the contract tests run against both)."""
    if request.param == "sim":
        rig, _ = sim_rig()
        return rig
    core = request.getfixturevalue("mm_core")
    return mm_rig(core)
