"""Shared test fixtures."""

import pytest

#: AIMC on Table 2's track (``flare=False``) at seed 0: the touchdown (x in m, sink in m/s)
#: for each Table 3 wind, pinned so that a change of the flare, the tail or the altimeter
#: cannot move the paper's track. They moved once, when the autopilot's main-wheel height took
#: the gear's x term with its right sign (nose up lowers the wheels behind the c.g.): from
#: (−1.590140, 0.462954), (−3.346932, 0.451778) and (−0.039806, 0.504949), the wheels having
#: been flown 1–3 cm low.
PAPER_TRACK = {"calm": (0.383933, 0.474956), "windward": (-0.089377, 0.460106),
               "headwind": (0.820708, 0.503880)}
#: The pin's tolerances (m, m/s). numba compiles the kernels for the processor it runs on (its
#: fused multiply-adds and vector widths), and 80 s of closed-loop flight with sensor noise
#: carry the last-bit differences into the touchdown: between an Intel Xeon and an AMD EPYC
#: x moved up to 0.31 mm and the sink 4e-6 m/s. A change of the flight moves them by
#: centimetres (above).
PAPER_TRACK_TOL = (2e-3, 5e-5)


@pytest.fixture
def on_paper_track():
    """``check(metrics, wind)``: the touchdown of ``metrics`` is the pinned one for ``wind``."""

    def check(m: dict, wind: str = "calm") -> None:
        x, sink = PAPER_TRACK[wind]
        assert m["x"] == pytest.approx(x, abs=PAPER_TRACK_TOL[0]), wind
        assert m["sink_rate"] == pytest.approx(sink, abs=PAPER_TRACK_TOL[1]), wind

    return check
