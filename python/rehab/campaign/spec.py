"""A campaign's definition: a TOML file of factors, expanded into rows.

A row is one walk: the keyword arguments of :func:`rehab.walk` and the
values of the factors that made it. Its ``id`` is a digest of those
arguments, so the same spec always gives the same rows, a rerun knows which
are done, and a row's noise seed is part of its definition::

    [campaign]
    name = "fig6-full-body"
    timeout_s = 900            # per walk (s of wall time)

    [walk]                     # every walk's arguments (rehab.walk's)
    plant = "rapier"
    steps = 10
    profile = "square:start=0.3"

    [factors]                  # their product; each a list
    strategy = ["op", "tr"]
    "profile.level" = [0.5, 0.7, 0.9]
    "profile.length" = [0.1, 0.5, 0.9]
    noise_seed = { first = 1, count = 10 }
    "settings.whole_body.toe_off_rad" = [0.03, 0.04]

or rows given one by one, each times the factors::

    [walk]
    plant = "rapier"

    [factors]
    noise_seed = { first = 1, count = 3 }

    [[rows]]
    label = "C350"             # (optional) its name in the tables
    profile = "torque:rates=0.65,1.0,gain=350"

    [[rows]]
    label = "K06"
    profile = "torque:rates=0.6,gain=300"

Without ``[[rows]]`` the walks are the product of the factors over
``[walk]``; with them, each row (over ``[walk]``) times the product of the
factors (an empty product is one walk): rows of patients times noise seeds,
say. A row's ``label`` names it in the tables and is not part of the walk.

A factor names an argument of ``rehab.walk`` (``strategy``, ``plant``,
``profile``, ``patient``, ``noise_seed``, ``steps``, ``reading``, ``loss``,
``planner_aware``), a field of the profile (``profile.level``,
``profile.rates`` as a list, ``profile.gain``...), or a setting
(``settings.`` and its path in ``docs/settings.md``), or ``push``: one
push of the pelvis, ``"FORCE_N,DIRECTION_DEG,AT_S[,DURATION_S]"``
(``pushes``: a list of them).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Tuple

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib  # type: ignore[no-redef]

#: The arguments of rehab.walk a campaign may set.
WALK_ARGUMENTS = (
    "plant",
    "strategy",
    "profile",
    "patient",
    "noise_seed",
    "settings",
    "steps",
    "loss",
    "planner_aware",
    "reading",
    "pushes",
)

#: Factors that repeat a cell rather than define it: the aggregation counts
#: over them.
REPEAT_FACTORS = ("noise_seed",)

#: The default time one walk may take before it is recorded as hung (s).
DEFAULT_TIMEOUT_S = 900.0


class SpecError(ValueError):
    """A campaign file that cannot be read as a campaign, with the place."""


@dataclass(frozen=True)
class Row:
    """One walk of a campaign."""

    #: Digest of ``walk`` (16 hex digits).
    id: str
    #: The keyword arguments of rehab.walk.
    walk: Dict[str, Any]
    #: The factor values that made it (``{"strategy": "op", ...}``).
    factors: Dict[str, Any]


@dataclass(frozen=True)
class Campaign:
    """A parsed campaign: its name, timeout and rows."""

    name: str
    timeout_s: float
    rows: List[Row]
    #: Factor names in the order of the file (the table's columns).
    factor_names: List[str] = field(default_factory=list)
    #: The TOML text it was read from.
    text: str = ""

    @property
    def cell_factors(self) -> List[str]:
        """The factors that define a cell (all but the repeats)."""
        return [f for f in self.factor_names if f not in REPEAT_FACTORS]


def parse_profile(text: str) -> Tuple[str, Dict[str, Any]]:
    """``"square:level=0.6,start=0.3"`` as ``("square", {"level": 0.6, ...})``;
    list fields (``rates=0.6,1.0``) as lists."""
    text = text.strip()
    if ":" not in text:
        return text, {}
    kind, rest = text.split(":", 1)
    fields: Dict[str, Any] = {}
    last = None
    for token in (t.strip() for t in rest.split(",") if t.strip()):
        if "=" in token:
            last, value = (s.strip() for s in token.split("=", 1))
            fields[last] = _number(value)
        elif last is not None:
            prior = fields[last]
            fields[last] = (prior if isinstance(prior, list) else [prior]) + [_number(token)]
        else:
            raise SpecError(f"profile {text!r}: {token!r} is not FIELD=VALUE")
    return kind.strip(), fields


def profile_text(kind: str, fields: Mapping[str, Any]) -> str:
    """The profile string of ``kind`` and ``fields`` (lists joined by commas)."""
    if not fields:
        return kind
    parts = []
    for k, v in fields.items():
        v = ",".join(_text(x) for x in v) if isinstance(v, (list, tuple)) else _text(v)
        parts.append(f"{k}={v}")
    return f"{kind}:{','.join(parts)}"


def _number(s: str) -> Any:
    try:
        return int(s)
    except ValueError:
        pass
    try:
        return float(s)
    except ValueError:
        return s


def _text(v: Any) -> str:
    return repr(v) if isinstance(v, float) else str(v)


def _values(name: str, spec: Any) -> List[Any]:
    if isinstance(spec, list):
        if not spec:
            raise SpecError(f"factor {name!r}: an empty list")
        return spec
    if isinstance(spec, dict) and set(spec) == {"first", "count"}:
        first, count = spec["first"], spec["count"]
        if not (isinstance(first, int) and isinstance(count, int) and count > 0):
            raise SpecError(f"factor {name!r}: first and count must be integers, count > 0")
        return list(range(first, first + count))
    raise SpecError(f"factor {name!r}: a list of values or {{first = N, count = M}}")


def _apply(walk: Dict[str, Any], name: str, value: Any) -> None:
    """Sets the factor ``name`` to ``value`` in the walk arguments."""
    if name.startswith("profile."):
        kind, fields = parse_profile(walk.get("profile", "nominal"))
        fields[name[len("profile."):]] = value
        walk["profile"] = profile_text(kind, fields)
    elif name.startswith("settings."):
        settings = dict(walk.get("settings") or {})
        settings[name[len("settings."):]] = value
        walk["settings"] = settings
    elif name == "push":
        walk["pushes"] = [value]
    elif name in WALK_ARGUMENTS:
        walk[name] = value
    else:
        raise SpecError(
            f"factor {name!r}: not an argument of rehab.walk ({', '.join(WALK_ARGUMENTS)}), "
            "'profile.FIELD' or 'settings.PATH'"
        )


def _canonical(walk: Mapping[str, Any]) -> Dict[str, Any]:
    out = dict(walk)
    if isinstance(out.get("settings"), dict):
        out["settings"] = _flat_settings(out["settings"])
    if out.get("patient") is not None:
        out["patient"] = [float(x) for x in out["patient"]]
    return out


def _flat_settings(settings: Mapping[str, Any], prefix: str = "") -> Dict[str, Any]:
    flat: Dict[str, Any] = {}
    for k, v in settings.items():
        path = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            flat.update(_flat_settings(v, path))
        else:
            flat[path] = v
    return dict(sorted(flat.items()))


def row_id(walk: Mapping[str, Any]) -> str:
    """The digest of a walk's arguments: the same arguments, the same id."""
    text = json.dumps(_canonical(walk), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _check_walk(where: str, walk: Mapping[str, Any]) -> None:
    unknown = set(walk) - set(WALK_ARGUMENTS)
    if unknown:
        raise SpecError(
            f"{where}: {', '.join(sorted(unknown))} not an argument of rehab.walk "
            f"({', '.join(WALK_ARGUMENTS)})"
        )


def parse(text: str, origin: str = "campaign") -> Campaign:
    """The campaign of a TOML text."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{origin}: {e}") from None
    unknown = set(doc) - {"campaign", "walk", "factors", "rows"}
    if unknown:
        raise SpecError(f"{origin}: unknown tables {sorted(unknown)} (campaign, walk, factors, rows)")
    head = doc.get("campaign", {})
    name = str(head.get("name", Path(origin).stem))
    timeout_s = float(head.get("timeout_s", DEFAULT_TIMEOUT_S))
    if not (math.isfinite(timeout_s) and timeout_s > 0):
        raise SpecError(f"{origin}: campaign.timeout_s must be a positive number of seconds")
    base = dict(doc.get("walk", {}))
    _check_walk(f"{origin}: [walk]", base)
    factors = doc.get("factors", {})
    listed = doc.get("rows", [])
    if not factors and not listed:
        raise SpecError(f"{origin}: no [factors] and no [[rows]]: nothing to run")
    names = list(factors)
    values = [_values(n, factors[n]) for n in names]
    listed_rows: List[Tuple[Dict[str, Any], Dict[str, Any]]] = []
    for given in listed:
        given = dict(given)
        made: Dict[str, Any] = {}
        if "label" in given:
            # A row's name for the tables: a factor, not an argument of the walk.
            made["label"] = str(given.pop("label"))
        made.update(given)
        listed_rows.append((given, made))
    extra = []
    for _, made in listed_rows:
        for n in made:
            if n not in names and n not in extra:
                extra.append(n)
    if "label" in extra:
        extra.remove("label")
        extra.insert(0, "label")
    rows: List[Row] = []
    for given, made in listed_rows or [({}, {})]:
        for combo in itertools.product(*values):
            walk = dict(base)
            for n, v in given.items():
                _apply(walk, n, v)
            for n, v in zip(names, combo):
                _apply(walk, n, v)
            rows.append(Row(row_id(walk), _canonical(walk), {**made, **dict(zip(names, combo))}))
    names = extra + names
    seen: Dict[str, int] = {}
    for i, r in enumerate(rows):
        if r.id in seen:
            raise SpecError(f"{origin}: rows {seen[r.id] + 1} and {i + 1} are the same walk")
        seen[r.id] = i
    return Campaign(name, timeout_s, rows, names, text)


def load(path: Path) -> Campaign:
    """The campaign of the TOML file at ``path``."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise SpecError(f"{path}: {e.strerror}") from None
    return parse(text, str(path))
