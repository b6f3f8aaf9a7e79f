"""The flare's targets: 1,000 landings per cell, every controller, with and without the flare.

Not a timing: the touchdown tables of ``docs/flare.md``, too long for ``make test``. Each cell
is one batch, landing i with seed 1 + i in every cell (the same gusts and sensor noise for
every controller and both modes). Prints the cells, then the targets beside the measured
values, then the vertical-velocity budget near the ground.
"""

from __future__ import annotations

from aimc.autoland import Flare, design_autopilot
from aimc.experiments import flare_study
from aimc.experiments.report import markdown_table

TITLE = "Flare: touchdowns, 1,000 landings per cell (seeds 1–1000)"
LANDINGS = 1000


#: The columns of the law comparison.
LAW_COLUMNS = ("bounced %", "mean sink (m/s)", "p99 sink (m/s)", "max sink (m/s)",
               "mean x (m)", "p95 abs x (m)", "max abs y (m)")


def law_comparison(rows: list[dict]) -> list[dict]:
    """AIMC with the flare, no and light turbulence: the default (time) law's rows of ``rows``
    beside the height law flown on the same seeds."""
    height = design_autopilot(flare=Flare(law="height"))
    out = []
    for turbulence in ("none", "light"):
        cells, _ = flare_study.monte_carlo(n=LANDINGS, turbulence=turbulence, design=height,
                                           controllers=("aimc",), flare_modes=(True,))
        for cell in cells:
            (time,) = (r for r in rows if r["flare"] and r["controller"] == "AIMC"
                       and r["turbulence"] == turbulence and r["wind"] == cell["wind"])
            for law, r in (("time", time), ("height", cell)):
                out.append({"turbulence": turbulence, "wind": cell["wind"], "law": law,
                            **{k: r[k] for k in LAW_COLUMNS}})
    return out


def run() -> list[dict]:
    design = design_autopilot()
    rows = []
    for turbulence in ("none", "light", "moderate"):
        cells, _ = flare_study.monte_carlo(n=LANDINGS, turbulence=turbulence, design=design)
        rows += cells
    print("#### The targets\n")
    print(markdown_table(flare_study.targets(rows), digits=3) + "\n")
    print("#### The height law beside the time law (AIMC, the same seeds)\n")
    print(markdown_table(law_comparison(rows), digits=3) + "\n")
    print("#### Vertical velocity near the ground (AIMC, 200 recorded landings per cell)\n")
    print(markdown_table(flare_study.sink_budget(design=design), digits=3) + "\n")
    return rows
