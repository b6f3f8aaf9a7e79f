"""The ISA against the published tables of the 1976 US Standard Atmosphere."""

import math

import numpy as np
import pytest

from aimc.uav import load_params, stall_speed, trim
from aimc.uav.atmosphere import (
    H_MIN,
    H_TOP,
    density,
    density_clamped,
    density_fast,
    geopotential_height,
    isa,
)

# U.S. Standard Atmosphere, 1976 (NOAA/NASA/USAF), Table I, by geometric altitude Z (m):
# temperature (K), pressure (Pa), density (kg/m³), speed of sound (m/s), five significant digits.
GEOMETRIC = [
    (0.0, 288.150, 1.01325e5, 1.2250, 340.29),
    (5000.0, 255.676, 5.4048e4, 7.3643e-1, 320.55),
    (11000.0, 216.774, 2.2700e4, 3.6480e-1, 295.15),
    (15000.0, 216.650, 1.2111e4, 1.9476e-1, 295.07),
    (20000.0, 216.650, 5.5293e3, 8.8910e-2, 295.07),
    (25000.0, 221.552, 2.5492e3, 4.0084e-2, 298.39),
    (30000.0, 226.509, 1.1970e3, 1.8410e-2, 301.71),
    (32000.0, 228.490, 8.8906e2, 1.3555e-2, 303.02),
]
# The same standard's layer bases by geopotential height H (m): temperature, pressure (its
# Table 4) and density.
GEOPOTENTIAL = [
    (11000.0, 216.65, 22632.06, 0.36392),
    (20000.0, 216.65, 5474.889, 0.08803),
    (32000.0, 228.65, 868.0187, 0.013225),
]


@pytest.mark.parametrize(("z", "T", "p", "rho", "a"), GEOMETRIC)
def test_isa_matches_the_1976_tables_by_geometric_altitude(z, T, p, rho, a):
    h = geopotential_height(z)
    got = isa(h)
    assert got["temperature"] == pytest.approx(T, abs=0.001)
    assert got["pressure"] == pytest.approx(p, rel=1e-4)
    assert got["density"] == pytest.approx(rho, rel=1e-4)
    assert got["speed_of_sound"] == pytest.approx(a, abs=0.01)
    assert density(h) == pytest.approx(rho, rel=1e-4)


@pytest.mark.parametrize(("h", "T", "p", "rho"), GEOPOTENTIAL)
def test_layer_bases_by_geopotential_height(h, T, p, rho):
    got = isa(h)
    assert got["temperature"] == pytest.approx(T, abs=1e-9)
    assert got["pressure"] == pytest.approx(p, rel=1e-5)  # R = 287.05287 against 287.0531
    assert density(h) == pytest.approx(rho, rel=1e-4)


def test_density_is_continuous_and_falls_through_every_layer():
    h = np.linspace(H_MIN, H_TOP, 74001)
    rho = isa(h)["density"]
    assert np.all(np.diff(rho) < 0)
    for base in (11000.0, 20000.0):
        below, above = density(base - 1e-6), density(base + 1e-6)
        assert above == pytest.approx(below, rel=1e-9)
    np.testing.assert_allclose([density(x) for x in h[::1000]], rho[::1000], rtol=1e-14)


def test_stall_speed_grows_above_the_tropopause():
    # at 30 km the air is a twentieth as dense as at 11 km: the stall speed √(ρ11/ρ30) times
    # higher, no longer clamped at its 11 km value
    params = load_params()
    v11, v30 = stall_speed(params, 11000.0)[0], stall_speed(params, 30000.0)[0]
    assert v30 / v11 == pytest.approx(math.sqrt(density(11000.0) / density(30000.0)), rel=1e-12)
    assert v30 > 4 * v11


def test_heights_outside_the_model_are_refused():
    for bad in (H_TOP + 1.0, 1e6, H_MIN - 1.0):
        with pytest.raises(ValueError, match=r"h = .* m is outside the modelled atmosphere: "
                                             r"the ISA here covers -5000 m to 32000 m"):
            density(bad)
        with pytest.raises(ValueError, match=r"h = .* outside the modelled atmosphere"):
            isa([0.0, bad])
        with pytest.raises(ValueError, match=r"altitude = .* outside the modelled atmosphere"):
            stall_speed(load_params(), bad)
        with pytest.raises(ValueError, match=r"altitude = .* outside the modelled atmosphere"):
            trim(load_params(), 45.0, 0.0, bad)
    with pytest.raises(ValueError, match="h must contain only finite"):
        isa([0.0, math.nan])
    with pytest.raises(TypeError, match="h must be a real number"):
        density("high")


def test_the_flight_kernel_clamps_at_the_ends_of_the_model():
    assert density_fast(1e6) == density(H_TOP) == density_clamped(H_TOP)
    assert density_fast(-1e6) == density(H_MIN)
    for h in (0.0, 2.5, 30.0, 5000.0, 10999.0):  # the table: within 1e-7
        assert density_fast(h) == pytest.approx(density(h), rel=1e-7)
    for h in (11000.0, 15000.0, 31000.0):  # above the table: the formulas
        assert density_fast(h) == density(h)
