"""The simulated rig: one physical world shared by every device, advanced by a virtual clock."""

from workbench.rig.sim.devices import make_sim_rig
from workbench.rig.sim.world import FaultSpec, World, WorldSpec

__all__ = ["FaultSpec", "World", "WorldSpec", "make_sim_rig"]
