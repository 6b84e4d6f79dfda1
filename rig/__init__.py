"""Hardware side of the workbench: device protocols, backends, the grasp procedure, trials and their log.

Modules: :mod:`workbench.rig.protocols` (typed device protocols whose public methods check
limits before a backend's ``_do_*`` hook), :mod:`workbench.rig.errors`, :mod:`workbench.rig.sim`
(``rig=sim``: one physical world behind every simulated device, on a virtual
clock), :mod:`workbench.rig.mmcore` (``rig=mmcore``: Micro-Manager through pymmcore-plus),
:mod:`workbench.rig.grasp` (the nine steps of Section 5), :mod:`workbench.rig.trials` (N trials per
condition, Wilson intervals), :mod:`workbench.rig.trial_log` (SQLite, WAL, synchronous=FULL),
:mod:`workbench.rig.experiment` and :mod:`workbench.rig.plugin` (``experiment=grasp_trials``).
The rig is a client of :mod:`workbench.focus` and :mod:`workbench.tracking`;
nothing in ``workbench`` imports it.
"""

# The folder rig/ is installed as workbench.rig (pyproject.toml's package-dir); importing it under
# the generic top-level name 'rig', as a checkout's working directory would allow, is refused.
if __name__ != "workbench.rig":
    raise ImportError(f"{__name__!r} is not a package of its own; import workbench.rig")
