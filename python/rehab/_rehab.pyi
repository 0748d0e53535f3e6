"""Type stubs of the compiled module ``rehab._rehab`` (pyo3, abi3)."""

from typing import Sequence, Tuple, Union, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
__all__ = ["plan_step", "feasible_durations", "StepPlan", "InfeasibleStepError", "__version__"]

_Vector = Union[Sequence[float], NDArray[np.floating]]
"""A fixed-length vector: a sequence of numbers or a 1-D NumPy array."""

_Interval = Tuple[float, float]
"""A closed interval of durations ``(lo, hi)`` in s; ``hi`` may be ``inf``."""

class InfeasibleStepError(ValueError):
    """No step duration within the bounds lets the CoP stay in the support
    polygon and reach the end state."""

    least_infeasible_duration: float
    """Duration (s, within the bounds) where the constraints are least
    violated: a fallback for a controller."""

@final
class StepPlan:
    """A planned step: the duration ``T^opt`` nearest the target, the feasible
    durations, and the minimum-energy CoP of each axis over ``[0, T^opt]``.
    Immutable; returned by :func:`plan_step`."""

    @property
    def duration(self) -> float:
        """Planned duration ``T^opt`` (s): the target if feasible and within
        the bounds, else the nearest allowed feasible duration."""
    @property
    def target_duration(self) -> float:
        """The target duration ``T^t`` the plan was asked for (s)."""
    @property
    def grants_target(self) -> bool:
        """Whether ``duration == target_duration``."""
    @property
    def feasible_durations(self) -> list[_Interval]:
        """All feasible durations, ignoring ``duration_bounds``: sorted,
        disjoint ``(lo, hi)`` intervals (s), ``hi`` possibly ``inf``."""
    @property
    def allowed_durations(self) -> list[_Interval]:
        """The feasible durations within ``duration_bounds`` (s)."""
    @property
    def energy(self) -> float:
        """``int_0^T |u(t)|^2 dt`` over both axes (m^2 s)."""
    @property
    def methods(self) -> Tuple[str, str]:
        """How each axis (x, y) was solved: ``"newton"``, ``"bang_bang"`` (at
        an end of the feasible set), ``"empty"`` (zero duration) or
        ``"best_effort"``."""
    @property
    def residual(self) -> float:
        """Largest mismatch of the reference with the boundary conditions (m);
        0 up to rounding when both axes converged."""
    def cop(self, t: ArrayLike) -> NDArray[np.float64]:
        """Reference CoP ``(u_x, u_y)`` (m) at ``t`` (s, clamped to
        ``[0, duration]``). A float gives shape ``(2,)``; an array of shape
        ``S`` gives ``S + (2,)``. NaN times give NaN."""
    def state(self, t: ArrayLike) -> NDArray[np.float64]:
        """Reference LIP state ``(c_x, c_y, v_x, v_y)`` (m, m/s) at ``t`` (s,
        clamped to ``[0, duration]``). A float gives shape ``(4,)``; an array
        of shape ``S`` gives ``S + (4,)``. NaN times give NaN."""
    def velocity_bounds(self, remaining_length: float) -> Tuple[float, float]:
        """Path velocities ``(min, max)`` (unit of ``remaining_length`` per s)
        keeping the step feasible with ``remaining_length >= 0`` still to
        travel. ``0`` / ``inf`` mean any slower / faster; ``(0, 0)`` if no
        duration is allowed. Raises ``ValueError`` for a negative or
        non-finite length."""
    def segments(self, axis: int) -> list[Tuple[float, float, str]]:
        """The CoP of ``axis`` (0 = x, 1 = y) as time-ordered segments
        ``(start, end, kind)`` (s), kind ``"min"``, ``"max"`` or ``"free"``.
        Raises ``ValueError`` for another axis."""
    def multipliers(self, axis: int) -> Tuple[float, float]:
        """Dual multipliers ``(mu1, mu2)`` (m) of ``axis``: on a free segment
        the CoP is ``mu1 exp(-omega t) + mu2 exp(-omega (T - t))``."""

def plan_step(
    x0: _Vector,
    xf: _Vector,
    target_duration: float,
    cop_min: _Vector,
    cop_max: _Vector,
    omega: float,
    duration_bounds: Tuple[float, float] = ...,
) -> StepPlan:
    """Plans a step (Problem 1).

    Finds the duration nearest ``target_duration`` (s) within
    ``duration_bounds = (T_min, T_max)`` (default ``(0.0, inf)``) for which a
    CoP inside ``[cop_min, cop_max]`` (m) drives the LIP of frequency
    ``omega`` (rad/s) from ``x0`` to ``xf`` (``(c_x, c_y, v_x, v_y)``, m and
    m/s), and the CoP minimising ``int |u|^2``.

    Raises :class:`InfeasibleStepError` (a ``ValueError``) if no such
    duration exists, and ``ValueError`` whose message names the argument for
    invalid input (non-finite numbers, wrong lengths, ``omega <= 0``,
    ``cop_min >= cop_max``, ``target_duration < 0``, bad bounds, magnitudes
    above 1e3).
    """

def feasible_durations(
    x0: _Vector,
    xf: _Vector,
    cop_min: _Vector,
    cop_max: _Vector,
    omega: float,
) -> list[_Interval]:
    """All durations (s) for which a CoP inside ``[cop_min, cop_max]`` drives
    the LIP from ``x0`` to ``xf``: sorted, disjoint ``(lo, hi)`` intervals,
    ``hi`` possibly ``inf``, possibly empty. Closed form. Raises ``ValueError``
    naming the argument for invalid input."""

def walk(
    *,
    plant: str = ...,
    strategy: str = ...,
    profile: str = ...,
    patient: Optional[list[float]] = ...,
    noise_seed: Optional[int] = ...,
    settings: Union[None, str, Mapping[str, Any]] = ...,
    steps: int = ...,
    log: Optional[str] = ...,
    loss: float = ...,
    planner_aware: bool = ...,
    reading: str = ...,
    ticks: bool = ...,
) -> Tuple[str, Optional[dict[str, np.ndarray]]]:
    """One walk of ``rehab walk`` (see ``rehab.walk``): its JSON summary as
    text and the per-tick columns (``None`` without ``ticks``)."""
