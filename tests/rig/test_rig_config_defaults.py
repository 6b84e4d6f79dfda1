"""The rig's Hydra schema repeats the Micro-Manager spec's defaults: they must not drift apart."""

from __future__ import annotations

from omegaconf import OmegaConf
from workbench.rig.experiment import mmcore_spec
from workbench.rig.mmcore import MMCoreSpec
from workbench.rig.plugin import MMCoreRigConfig


def test_mmcore_config_defaults_are_the_spec_defaults():
    assert mmcore_spec(OmegaConf.structured(MMCoreRigConfig())) == MMCoreSpec()
