"""One walk of the controller, in-process: the same walk as ``rehab walk``.

``rehab.walk(...)`` builds the walk that ``rehab walk`` builds from the same
arguments (the Rust crate ``rehab-walk`` defines it once for both), runs it
with the GIL released and returns a :class:`WalkResult`: every field of
``rehab walk --json`` and, per tick, the controller's and the plant's
figures as NumPy arrays. A walk that falls is a result (``result.fell``),
not an exception; a bad argument raises ``ValueError`` naming it.

>>> import rehab
>>> r = rehab.walk(plant="lip", strategy="tr", steps=2,
...                profile="square:level=0.6,start=0.3,length=0.5")
>>> r.fell, r.steps_completed, r.ticks["cop"].shape[1]
(False, 2, 2)
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from os import PathLike
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _rehab

#: The names of the codes of ``ticks["phase"]``.
PHASES = ("initial_double", "single", "double", "final_double", "done")

#: The per-tick arrays (``WalkResult.ticks``): name, unit, shape per tick.
TICK_COLUMNS = {
    "time_s": ("s", "controller time"),
    "phase": ("code", "index into PHASES"),
    "step": ("", "step number, 0 in the initial double support"),
    "sigma": ("rad", "the guide's set point sigma*"),
    "target_rate": ("1", "the patient's wish, 1 = nominal (Eq. 5)"),
    "planned_rate": ("1", "the rate the reference follows (TR or Problem 1)"),
    "rate_bounds": ("1", "(min, max) feasible rates (OP)"),
    "cop": ("m", "(x, y) measured CoP, world (NaN in the air)"),
    "reference_cop": ("m", "(x, y) u*, world"),
    "desired_cop": ("m", "(x, y) u^d after the DCM admittance (Eq. 7)"),
    "com": ("m, m/s", "(x, y, vx, vy) true CoM state, world"),
    "reference_com": ("m, m/s", "(x, y, vx, vy) x*, world"),
    "dcm": ("m", "(x, y) measured DCM, world"),
    "reference_dcm": ("m", "(x, y) reference DCM, world"),
    "support_box": ("m", "(min_x, min_y, max_x, max_y) of the soles on the ground"),
    "foot_force_n": ("N", "(left, right) sole normal force; NaN on the reduced plant"),
    "flags": ("bits", "the controller's fallback flags"),
}


@dataclass(frozen=True)
class WalkResult:
    """The outcome of one walk.

    ``summary`` is the JSON summary of ``rehab walk --json`` (a dict); its
    fields read as attributes too (``result.fell``, ``result.steps_completed``,
    ``result.landing_errors_m``...). ``ticks`` maps each name of
    :data:`TICK_COLUMNS` to an array with one row per tick (empty if the walk
    was run with ``ticks=False``).
    """

    summary: dict
    ticks: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __getattr__(self, name: str) -> Any:
        summary = object.__getattribute__(self, "summary")
        if name in summary:
            return summary[name]
        raise AttributeError(f"WalkResult has no field {name!r}")

    @property
    def phase_names(self) -> np.ndarray:
        """``ticks["phase"]`` as names."""
        return np.asarray(PHASES)[self.ticks["phase"]]

    def __repr__(self) -> str:
        s = self.summary
        outcome = "fell: " + s["fall_reason"] if s["fell"] else "stood"
        return (
            f"WalkResult({s['plant']} {s['strategy']} {s['profile']!r}, "
            f"{s['steps_completed']}/{s['steps_requested']} steps, {outcome}, "
            f"{s['ticks']} ticks)"
        )


def walk(
    plant: str = "lip",
    strategy: str = "op",
    profile: str = "nominal",
    patient: Optional[Sequence[float]] = None,
    noise_seed: Optional[int] = None,
    settings: Union[None, str, Mapping[str, Any]] = None,
    steps: int = 10,
    log: Union[None, str, PathLike] = None,
    *,
    loss: float = 0.0,
    planner_aware: bool = False,
    reading: str = "eq5",
    pushes: Sequence[Union[str, Sequence[float]]] = (),
    ticks: bool = True,
) -> WalkResult:
    """Runs one walk and returns its :class:`WalkResult`.

    Arguments are those of ``rehab walk``:

    - ``plant``: ``"lip"`` (reduced) or ``"rapier"`` (full body);
    - ``strategy``: ``"op"`` (online planning, Problem 1) or ``"tr"``;
    - ``profile``: ``"nominal"``, ``"square:level=0.6,start=0.3,length=0.5"``,
      ``"steps:rates=1.0,0.6"`` or ``"torque:rates=0.6,1.3[,gain=G][,limit=L]"``;
    - ``patient``: ``(height_m, mass_kg[, step_m])``, another patient in the
      exoskeleton (full body);
    - ``noise_seed``: the full body's sensors with the device's noise;
    - ``settings``: a TOML text or a dict of paths to values, nested or
      dotted (``{"whole_body.toe_off_rad": 0.04}``; ``docs/settings.md``);
    - ``steps``: 1 to 1000; ``log``: an MCAP file of every tick, byte for
      byte the one ``rehab walk --log`` writes;
    - ``loss``, ``planner_aware``: the reduced plant's CoP loss (m);
      ``reading``: ``"eq5"`` or ``"dynamic"`` (full body);
    - ``pushes``: pushes of the pelvis (full body), each
      ``"FORCE_N,DIRECTION_DEG,AT_S[,DURATION_S]"`` or the same numbers as a
      tuple (horizontal, world: 0 deg forward, 90 deg left; 0.2 s if no
      duration);
    - ``ticks``: keep the per-tick arrays (a full-body walk's are about
      16,000 rows).
    """
    if patient is not None:
        try:
            patient = [float(x) for x in patient]
        except (TypeError, ValueError) as e:
            raise ValueError(f"patient: (height_m, mass_kg[, step_m]) numbers: {e}") from None
    if log is not None:
        log = str(log)
    if isinstance(pushes, str):
        pushes = [pushes]
    try:
        pushes = [p if isinstance(p, str) else ",".join(repr(float(x)) for x in p) for p in pushes]
    except (TypeError, ValueError) as e:
        raise ValueError(f"pushes: each a text or (force_n, direction_deg, at_s[, duration_s]): {e}") from None
    summary, columns = _rehab.walk(
        plant=plant,
        strategy=strategy,
        profile=profile,
        patient=patient,
        noise_seed=noise_seed,
        settings=settings,
        steps=steps,
        log=log,
        loss=loss,
        planner_aware=planner_aware,
        reading=reading,
        pushes=pushes,
        ticks=ticks,
    )
    return WalkResult(json.loads(summary), columns or {})
