"""The flare's targets: 1,000 landings per cell, every controller, with and without the flare.

Not a timing: the touchdown tables of ``docs/flare.md``, too long for ``make test``. Each cell
is one batch, landing i with seed 1 + i in every cell (the same gusts and sensor noise for
every controller and both modes). Prints the cells, then the targets beside the measured
values, then the vertical-velocity budget near the ground.
"""

from __future__ import annotations

from aimc.autoland import design_autopilot
from aimc.experiments import flare_study
from aimc.experiments.report import markdown_table

TITLE = "Flare: touchdowns, 1,000 landings per cell (seeds 1–1000)"
LANDINGS = 1000


def run() -> list[dict]:
    design = design_autopilot()
    rows = []
    for turbulence in ("none", "light", "moderate"):
        cells, _ = flare_study.monte_carlo(n=LANDINGS, turbulence=turbulence, design=design)
        rows += cells
    print("#### The targets\n")
    print(markdown_table(flare_study.targets(rows), digits=3) + "\n")
    print("#### Vertical velocity near the ground (AIMC, 200 recorded landings per cell)\n")
    print(markdown_table(flare_study.sink_budget(design=design), digits=3) + "\n")
    return rows
