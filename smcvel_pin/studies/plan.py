"""Which run is which: run index → grid point, random draw, controller, parameters, seed.

The runs of a study are enumerated in a fixed order: grid points (the first axis varies
slowest) × random draws × controllers (the innermost), so that the controllers of one
plant are neighbours and see the *same* plant and the same sensor noise (paired
comparisons). With P the plant index (grid point × samples + draw) and s the study seed:

- the grid values come from P alone;
- each random parameter is drawn from ``numpy.random.default_rng(SeedSequence([s, P,
  crc32(name)]))``, so adding a parameter to a study changes no other parameter's draws;
- the simulation's seed (the sensors' noise) is ``SeedSequence([s, P]).generate_state(1)``.

Nothing depends on which worker runs what, or when: same seed, same rows.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validation as val
from ..exceptions import StudyError
from .parameters import PARAMETERS
from .spec import Study


@val.known_keywords
@dataclass(frozen=True)
class RunPoint:
    """One run's place in the study and its varied parameters.

    Attributes:
        run: run index (0 .. n_runs − 1); plant: plant index; point: grid point index;
        draw: random draw at that point; controller: the controller's label;
        seed: the simulation seed (sensor noise).
        values: varied parameter → its value (a float, or a tuple per link/joint).
    """

    run: int
    plant: int
    point: int
    draw: int
    controller: str
    seed: int
    values: dict[str, float | tuple[float, ...]]

    def columns(self) -> dict[str, float]:
        """The values as result columns: ``name``, or ``name_j`` per link/joint j."""
        out: dict[str, float] = {}
        for name, v in self.values.items():
            if isinstance(v, tuple):
                out.update({f"{name}_{j}": x for j, x in enumerate(v)})
            else:
                out[name] = v
        return out


@val.known_keywords
class RunPlan:
    """The enumeration of a study's runs (see the module docstring).

    Args:
        study: the study.
        nv: joints of the robot (per-joint and per-link draws; links = joints here).
    """

    def __init__(self, study: Study, nv: int) -> None:
        self.study, self.nv = study, nv
        self.axes = list(study.grid.items())
        self.shape = study.grid_shape
        self.labels = study.labels
        self.n_runs = study.n_runs

    def point(self, index: int) -> RunPoint:
        """The run with this index."""
        if (
            isinstance(index, bool)
            or not isinstance(index, int | np.integer)
            or not (0 <= index < self.n_runs)
        ):
            raise StudyError(f"run index {index!r} is not allowed: 0 .. {self.n_runs - 1}")
        s = self.study
        plant, c = divmod(int(index), len(self.labels))
        point, draw = divmod(plant, s.samples)
        values: dict[str, float | tuple[float, ...]] = {}
        if self.axes:
            where = np.unravel_index(point, self.shape)
            for (name, axis), k in zip(self.axes, where, strict=True):
                values[name] = axis[int(k)]
        for name, dist in s.random.items():
            p = PARAMETERS[name]
            ss = np.random.SeedSequence([s.seed, plant, zlib.crc32(name.encode())])
            rng = np.random.default_rng(ss)
            size = 1 if dist.per == "common" else self.nv
            x = dist.sample(rng, size)
            if p.integer:
                x = np.maximum(np.round(x), p.minimum if p.minimum is not None else -np.inf)
            if dist.per == "common":
                values[name] = float(x[0])
            else:
                values[name] = tuple(float(v) for v in x)
        seed = int(np.random.SeedSequence([s.seed, plant]).generate_state(1)[0])
        return RunPoint(int(index), plant, point, draw, self.labels[c], seed, values)

    def column_names(self) -> list[str]:
        """The parameter columns every row has, in order."""
        names: list[str] = []
        for name, _ in self.axes:
            names.append(name)
        for name, dist in self.study.random.items():
            if dist.per == "common":
                names.append(name)
            else:
                names.extend(f"{name}_{j}" for j in range(self.nv))
        return names

    def describe(self) -> dict[str, Any]:
        return {
            "n_runs": self.n_runs,
            "n_points": self.study.n_points,
            "samples": self.study.samples,
            "controllers": list(self.labels),
            "grid_shape": list(self.shape),
            "order": "grid points (first axis slowest) x draws x controllers",
        }


__all__ = ["RunPlan", "RunPoint"]
