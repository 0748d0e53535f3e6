"""Patient-driven walking on a self-balanced exoskeleton, from Python.

The exact step planner of Problem 1 (seed paper, section III-B): given the
current LIP state ``x0``, the end state ``xf`` of the step, the support
rectangle ``[cop_min, cop_max]`` and the LIP frequency ``omega``, it finds the
feasible step durations in closed form, the duration nearest the patient's
target, and the minimum-energy centre of pressure (CoP) over the step.

States are ``(c_x, c_y, v_x, v_y)`` in m and m/s in the support-foot frame
(centre the rectangle on the foot: the cost ``int |u|^2`` depends on the
origin), CoP bounds ``(u_x, u_y)`` in m, ``omega`` in rad/s, times in s.

>>> import rehab
>>> plan = rehab.plan_step((-0.05, 0.0, 0.30, 0.0), (0.10, 0.0, 0.30, 0.0), 0.6,
...                        (-0.10, -0.05), (0.15, 0.05), 3.3)
>>> round(plan.duration, 3), plan.cop([0.0, 0.3]).shape
(0.6, (2, 2))
"""

from ._rehab import (
    InfeasibleStepError,
    StepPlan,
    __version__,
    feasible_durations,
    plan_step,
)
from .gait import JOINT_NAMES, load_gait
from .log import read_events, read_log, read_metadata
from .walking import PHASES, TICK_COLUMNS, WalkResult, walk

# The figure functions need matplotlib: imported on first use, so that
# ``import rehab`` stays numpy-only.
_FIGURES = {
    "load_walk": "figures",
    "plot_log_figures": "figures",
    "plot_stability": "figures",
    "plot_gait": "plots",
}


def __getattr__(name):
    module = _FIGURES.get(name)
    if module is None:
        raise AttributeError(f"module 'rehab' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f".{module}", __name__), name)


__all__ = [
    "InfeasibleStepError",
    "load_walk",
    "plot_gait",
    "plot_log_figures",
    "plot_stability",
    "JOINT_NAMES",
    "load_gait",
    "read_events",
    "read_log",
    "read_metadata",
    "StepPlan",
    "feasible_durations",
    "plan_step",
    "PHASES",
    "TICK_COLUMNS",
    "WalkResult",
    "walk",
    "__version__",
]
