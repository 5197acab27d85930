"""The runs of a study: which parameter values each walk gets (its design of experiments).

A study's dimensions are numeric leaves of the parameter file (dotted paths, e.g. body.mass,
or prosthesis.stiffness of a run with a prosthesis) and three categorical ones, the scenario,
the gait source and the prosthesis (none, or robian walk's --prosthesis SIDE:KIND). A design
turns them into points, one dict {dimension: value} per walk:

- one-at-a-time (the default): each value of each dimension alone, the rest nominal;
- grid: every combination of the listed values;
- random N / Latin hypercube N (McKay, Beckman and Conover 1979): N points drawn in the
  numeric ranges, seeded, so that a design is reproducible and its seed is recorded; the
  categorical values are crossed with them.

The nominal run (the empty point) always comes first: every row is read against it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Dimensions that are not numeric leaves of the parameter file.
CATEGORICAL = ("scenario", "gait", "prosthesis")
#: The designs `robian study` knows.
DESIGNS = ("one-at-a-time", "grid", "random", "lhs")

Point = dict[str, float | str]


@dataclass(frozen=True)
class Dimension:
    """One thing a study varies: key (a dotted parameter path, or "scenario" / "gait") and
    either values (listed) or a numeric range low..high (random and LHS designs)."""

    key: str
    values: tuple[float | str, ...] = ()
    low: float | None = None
    high: float | None = None

    @property
    def categorical(self) -> bool:
        """True for the scenario, gait and prosthesis dimensions."""
        return self.key in CATEGORICAL

    @property
    def ranged(self) -> bool:
        """True when the dimension is a numeric range (KEY=LOW:HIGH)."""
        return self.low is not None


def parse_dimension(text: str) -> Dimension:
    """'body.mass=24,26' (values), 'body.mass=20:110' (a range), 'scenario=robian,human' or
    'prosthesis=none,left:passive' (the values checked by study.with_prosthesis).

    Raises ValueError naming the bad part.
    """
    key, sep, spec = text.partition("=")
    key = key.strip()
    if not sep or not key or not spec:
        raise ValueError(
            f"dimension {text!r} is not KEY=V1[,V2...] or KEY=LOW:HIGH (e.g. body.mass=24,26)"
        )
    if key in CATEGORICAL:
        values = tuple(v.strip() for v in spec.split(","))
        if any(not v for v in values):
            raise ValueError(f"dimension {text!r}: an empty value")
        return Dimension(key, values)
    if ":" in spec:
        lo_text, _, hi_text = spec.partition(":")
        lo, hi = _number(text, lo_text), _number(text, hi_text)
        if not lo < hi:
            raise ValueError(f"dimension {text!r}: the range needs LOW < HIGH, got {lo:g}:{hi:g}")
        return Dimension(key, (), lo, hi)
    return Dimension(key, tuple(_number(text, v) for v in spec.split(",")))


def _number(text: str, v: str) -> float:
    try:
        x = float(v)
    except ValueError:
        raise ValueError(f"dimension {text!r}: {v!r} is not a number") from None
    if not math.isfinite(x):
        raise ValueError(f"dimension {text!r}: {v!r} is not a finite number")
    return x


def one_at_a_time(dims: Sequence[Dimension]) -> list[Point]:
    """The nominal point, then each listed value of each dimension alone."""
    _need_values(dims, "one-at-a-time")
    return [{}] + [{d.key: v} for d in dims for v in d.values]


def grid(dims: Sequence[Dimension]) -> list[Point]:
    """The nominal point, then every combination of the dimensions' listed values."""
    _need_values(dims, "grid")
    keys = [d.key for d in dims]
    return [{}] + [
        dict(zip(keys, c, strict=True)) for c in itertools.product(*(d.values for d in dims))
    ]


def sampled(dims: Sequence[Dimension], n: int, seed: int, method: str) -> list[Point]:
    """The nominal point, then n points drawn in the numeric ranges ("random": uniform;
    "lhs": a Latin hypercube, one point in each of n equal strata of every range), crossed
    with every combination of the categorical values. seed: numpy's default_rng seed."""
    if n < 1:
        raise ValueError(f"a {method} design needs n >= 1 points, got {n}")
    ranged = [d for d in dims if not d.categorical]
    listed = [d for d in dims if d.categorical]
    bad = [d.key for d in ranged if not d.ranged]
    if bad or not ranged:
        raise ValueError(
            f"a {method} design needs numeric ranges KEY=LOW:HIGH"
            + (f"; {', '.join(bad)} lists values" if bad else "; none given")
        )
    rng = np.random.default_rng(seed)
    k = len(ranged)
    if method == "random":
        u = rng.random((n, k))
    elif method == "lhs":
        u = unit_latin_hypercube(n, k, rng)
    else:
        raise ValueError(f"unknown design {method!r}; known: random, lhs")
    lows = np.array([d.low for d in ranged])
    highs = np.array([d.high for d in ranged])
    x = lows + u * (highs - lows)
    points: list[Point] = [{}]
    combos = list(itertools.product(*(d.values for d in listed))) or [()]
    for row in x:
        numeric = {d.key: float(v) for d, v in zip(ranged, row, strict=True)}
        for c in combos:
            points.append(numeric | dict(zip([d.key for d in listed], c, strict=True)))
    return points


def unit_latin_hypercube(n: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """(n, k) points in [0, 1)^k, one in each of the n equal strata of every axis (McKay et
    al. 1979): one draw per stratum and axis, the strata shuffled independently per axis."""
    u = (np.arange(n)[:, None] + rng.random((n, k))) / n
    for j in range(k):
        u[:, j] = u[rng.permutation(n), j]
    return u


def design(dims: Sequence[Dimension], method: str, n: int = 0, seed: int = 0) -> list[Point]:
    """The points of a design (DESIGNS) over dims; n and seed for random and lhs."""
    if method == "one-at-a-time":
        return one_at_a_time(dims)
    if method == "grid":
        return grid(dims)
    if method in ("random", "lhs"):
        return sampled(dims, n, seed, method)
    raise ValueError(f"unknown design {method!r}; known: {', '.join(DESIGNS)}")


def _need_values(dims: Sequence[Dimension], method: str) -> None:
    ranged = [d.key for d in dims if d.ranged]
    if ranged:
        raise ValueError(
            f"a {method} design takes listed values (KEY=V1,V2); {', '.join(ranged)} is a "
            "range: use --random N or --lhs N for ranges"
        )


def label(point: Point) -> str:
    """'(nominal)' or 'body.mass=24 contact.friction=0.7'."""
    if not point:
        return "(nominal)"
    return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in point.items())
