"""Fly the paper's UAV down the standard track with AIMC in the pitch-rate loop, and plot it.

One landing in the paper's "windward" wind (6 m/s from behind, 10 m/s from the west; NED
(6, 10, 0) m/s) with sensor noise, flared before touchdown (``flare=False`` flies Table 2's
track exactly and gives Table 3's numbers); the figure shows height, speeds, sink rate and pitch
against time.

Run: python examples/fly_a_landing.py [FIGURE.png]
"""

import sys

from aimc.autoland import fly

result = fly("aimc", wind=(6.0, 10.0, 0.0), seed=0)
m = result.metrics[0]
print(f"touchdown at x = {m['x']:.1f} m, y = {m['y']:.2f} m from the aim point")
print(f"sink rate {m['sink_rate']:.2f} m/s, pitch {m['pitch_deg']:.1f}°, airspeed "
      f"{m['airspeed']:.1f} m/s, roll-out {m['rollout_distance']:.0f} m")
print(f"flare from {m['flare_height']:.2f} m; crabbed {m['crab_deg']:.1f}° into the wind, the "
      f"wheels moving {m['drift_velocity']:.1f} m/s sideways at touchdown")
figure = result.plot()
path = sys.argv[1] if len(sys.argv) > 1 else "landing.png"
figure.savefig(path, dpi=100)
print(f"wrote {path}")
