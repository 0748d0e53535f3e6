"""Read the nominal gait CSV written by ``rehab gait`` (``assets/gait/nominal.csv``).

One step: double support (phase 0) then single support on the left foot
while the right foot swings (phase 1); the next step is its mirror
(``y -> -y``, legs swapped) shifted by ``step_length_m`` along ``x``.
World frame: ``x`` forward, ``y`` left, ``z`` up, metres, on the ground.

Pure NumPy: imports nothing from the compiled ``rehab._rehab``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Dict, Union

import numpy as np

#: Joint names, in the column order ``q0..q11``.
JOINT_NAMES = (
    "left_hip_abduction",
    "left_hip_rotation",
    "left_hip_flexion",
    "left_knee",
    "left_ankle_flexion",
    "left_ankle_inversion",
    "right_hip_abduction",
    "right_hip_rotation",
    "right_hip_flexion",
    "right_knee",
    "right_ankle_flexion",
    "right_ankle_inversion",
)


def _columns() -> list:
    cols = ["t", "phase"] + [f"q{j}" for j in range(12)]
    for group in ("pelvis", "com"):
        cols += [f"{group}_{a}" for a in "xyz"]
    cols += ["cop_x", "cop_y"]
    for group in ("left_foot", "right_foot"):
        cols += [f"{group}_{a}" for a in "xyz"]
    return cols


def load_gait(path: Union[str, Path]) -> Dict[str, np.ndarray]:
    """Load a nominal gait CSV.

    Returns a dict of NumPy arrays (``N`` samples):

    - ``t`` (N,): time since the start of the step (s)
    - ``phase`` (N,): 0 = double support, 1 = single support (int)
    - ``q`` (N, 12): joint angles (rad), order :data:`JOINT_NAMES`
    - ``pelvis`` (N, 3): pelvis frame origin (m)
    - ``com`` (N, 3): whole-body CoM (m)
    - ``cop`` (N, 2): reference CoP of the LIP cycle (m)
    - ``left_foot``, ``right_foot`` (N, 3): sole frame origins (m)
    - ``joint_names`` (12,): the joint names (str)
    - one 0-d float array per ``# key = value`` figure of the header
      (``rate_hz``, ``step_length_m``, ``step_width_m``, ``single_support_s``,
      ``double_support_s``, ``com_height_m``, ``foot_min_x_m`` ...).

    Raises ``ValueError`` if the header is not the expected one.
    """
    figures: Dict[str, np.ndarray] = {}
    header = None
    skip = 0
    with open(path, "r", encoding="utf-8") as f:
        for line in f:
            skip += 1
            if line.startswith("#"):
                body = line[1:]
                if "=" in body and ":" not in body.split("=")[0]:
                    key, value = body.split("=", 1)
                    try:
                        figures[key.strip()] = np.array(float(value))
                    except ValueError:
                        pass
                continue
            header = line.strip()
            break
    expected = ",".join(_columns())
    if header != expected:
        raise ValueError(f"{path}: header {header!r} is not {expected!r}")
    data = np.loadtxt(path, delimiter=",", skiprows=skip, ndmin=2)
    if data.shape[1] != len(_columns()):
        raise ValueError(f"{path}: {data.shape[1]} columns instead of {len(_columns())}")
    out: Dict[str, np.ndarray] = {
        "t": data[:, 0],
        "phase": data[:, 1].astype(int),
        "q": data[:, 2:14],
        "pelvis": data[:, 14:17],
        "com": data[:, 17:20],
        "cop": data[:, 20:22],
        "left_foot": data[:, 22:25],
        "right_foot": data[:, 25:28],
        "joint_names": np.array(JOINT_NAMES),
    }
    out.update(figures)
    return out
