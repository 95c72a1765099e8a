"""The paper's Mamdani fuzzy controller (Table 1) built with scikit-fuzzy's control API.

Sets NB..PB: seven triangles centred evenly on [-U, U] (spacing U/3) with half-width width*U/3,
for both inputs and the output; AND = min, aggregation = max, centroid defuzzification on the
sampled output universe [-U, U]; inputs saturate at +-U (docs/controller.md). The rule base is
typed in from the paper's Table 1, rows EC, columns E.
"""

from __future__ import annotations

import numpy as np
import skfuzzy as fuzz
from skfuzzy import control as ctrl

NAMES = ["NB", "NM", "NS", "ZE", "PS", "PM", "PB"]

# Table 1 of the paper, as printed: TABLE1[EC][E].
TABLE1 = """
NB: NB NB NB NM NM NS ZE
NM: NB NB NM NM NS ZE PS
NS: NB NM NM NS ZE PS PM
ZE: NM NM NS ZE PS PM PM
PS: NM NS ZE PS PM PM PB
PM: NS ZE PS PM PM PB PB
PB: ZE PS PM PM PB PB PB
"""


def rule_table() -> dict[tuple[str, str], str]:
    rules = {}
    for line in TABLE1.strip().splitlines():
        ec, outs = line.split(":")
        for e, out in zip(NAMES, outs.split()):
            rules[(e, ec.strip())] = out
    return rules


class SkfuzzyFlc:
    """FLC(e, ec) on normalized inputs; `points` samples per universe (a multiple of 6, plus 1,
    keeps every triangle corner on the grid for width = 1)."""

    def __init__(self, universe: float = 1.0, width: float = 1.0, points: int = 6 * 4000 + 1):
        self.U = universe
        grid = np.linspace(-universe, universe, points)
        e = ctrl.Antecedent(grid, "e")
        ec = ctrl.Antecedent(grid, "ec")
        u = ctrl.Consequent(grid, "u", defuzzify_method="centroid")
        hw = width * universe / 3.0
        for var in (e, ec, u):
            for i, name in enumerate(NAMES):
                c = (i - 3) * universe / 3.0
                var[name] = fuzz.trimf(grid, [c - hw, c, c + hw])
        rules = [ctrl.Rule(e[a] & ec[b], u[out]) for (a, b), out in rule_table().items()]
        self.sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))

    def __call__(self, e: float, ec: float) -> float:
        self.sim.input["e"] = float(np.clip(e, -self.U, self.U))
        self.sim.input["ec"] = float(np.clip(ec, -self.U, self.U))
        self.sim.compute()
        return float(self.sim.output["u"])
