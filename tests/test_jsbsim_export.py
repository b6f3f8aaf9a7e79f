"""The exported JSBSim aircraft: it loads, its mass, gravity, air, thrust, surfaces and gear are
those of the parameter file (checked against hand formulas), and it trims, linearises and
flies doublets as our own engine does (aimc.uav.trim, linearize, modes, Aircraft), within the
targets of aimc.jsbsim.validate.TOLERANCES."""

import math
import os

import numpy as np
import pytest

jsbsim = pytest.importorskip("jsbsim")

from aimc.jsbsim import export_jsbsim  # noqa: E402
from aimc.jsbsim.export import KG_PER_SLUG, M_PER_FT, N_PER_LBF  # noqa: E402
from aimc.jsbsim.model import JSBSimModel, geometric_height  # noqa: E402
from aimc.jsbsim.validate import TOLERANCES, compare, doublets, load_exported  # noqa: E402
from aimc.uav import linearize, load_params, modes, trim  # noqa: E402
from aimc.uav.atmosphere import G0, RHO0, density  # noqa: E402

CRUISE = (50.0, 0.0, 4000.0)  # Table 1: 50 m/s, level, 4000 m
LANDING = (45.0, -math.asin(2.0 / 45.0), 50.0)  # the landing approach


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def exported(params, tmp_path_factory):
    root = tmp_path_factory.mktemp("jsbsim")
    export_jsbsim(params, root)
    return root


_MODELS = {}


def jsbsim_model(exported, params):
    """The exported aircraft as a JSBSimModel (built once: it sweeps and probes JSBSim)."""
    if exported not in _MODELS:
        _MODELS[exported] = JSBSimModel(exported, params=params)
    return _MODELS[exported]


def test_export_writes_a_loadable_aircraft_with_its_source(params, tmp_path):
    path = export_jsbsim(params, tmp_path / "new" / "root", name="my_uav")
    assert path == tmp_path / "new" / "root" / "aircraft" / "my_uav" / "my_uav.xml"
    assert "aimc/data/uav200.toml" in path.read_text().split("-->")[0]
    fdm = jsbsim.FGFDMExec(str(tmp_path / "new" / "root"))
    fdm.set_debug_level(0)
    assert fdm.load_model("my_uav")
    # self-contained: the wheel's own root with the aircraft path pointed at the export
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(str(tmp_path / "new" / "root" / "aircraft"))
    assert fdm.load_model("my_uav")


def test_the_export_carries_its_parameter_file(params, tmp_path):
    from aimc.jsbsim.export import PARAMS_FILE, params_toml
    from aimc.uav import parse_params

    path = export_jsbsim(params, tmp_path, name="carried")
    again = parse_params((path.parent / PARAMS_FILE).read_text())
    assert np.array_equal(again.vector(), params.vector())
    assert parse_params(params_toml(params)).values == params.values
    # the directory alone flies with that file's design and Table 2's track
    model = JSBSimModel(tmp_path)
    assert model.params is not None and model.params.values == params.values
    assert model.default_track().ground_speed == 45.0


def test_mass_inertia_gravity_and_air_are_ours(params, exported):
    fdm = load_exported(exported)
    h = 4000.0
    fdm["ic/h-sl-ft"] = geometric_height(h) / M_PER_FT
    fdm["ic/vt-fps"] = 50.0 / M_PER_FT
    fdm.run_ic()
    # JSBSim turns the weight (lb) into slugs with its own g, 32.174049 ft/s² (1.4e-8 apart)
    assert fdm["inertia/mass-slugs"] * KG_PER_SLUG == pytest.approx(200.0, rel=1e-7)
    slug_ft2 = KG_PER_SLUG * M_PER_FT ** 2
    inertia = params.inertia
    assert fdm["inertia/ixx-slugs_ft2"] * slug_ft2 == pytest.approx(inertia[0, 0], rel=1e-9)
    assert fdm["inertia/iyy-slugs_ft2"] * slug_ft2 == pytest.approx(inertia[1, 1], rel=1e-9)
    assert fdm["inertia/izz-slugs_ft2"] * slug_ft2 == pytest.approx(inertia[2, 2], rel=1e-9)
    # flat, non-rotating planet with standard gravity: 8 ppm less at 4 km on a 10⁹ m sphere
    g = fdm["accelerations/gravity-ft_sec2"] * M_PER_FT
    assert g == pytest.approx(G0 * (1e9 / (1e9 + geometric_height(h))) ** 2, rel=1e-9)
    rho = fdm["atmosphere/rho-slugs_ft3"] * KG_PER_SLUG / M_PER_FT ** 3
    assert rho == pytest.approx(density(h), rel=1e-5)


def test_product_of_inertia_sign_matches_ours(params, tmp_path):
    # a large Ixz (∫xz dm) couples roll and yaw: the Dutch roll moves if the sign were wrong
    tilted = params.with_values(mass={"Ixz": 40.0})
    export_jsbsim(tilted, tmp_path)
    fdm = load_exported(tmp_path)
    model = JSBSimModel(tmp_path, params=tilted)
    point = model.trim(*CRUISE, fdm=fdm)
    slug_ft2 = KG_PER_SLUG * M_PER_FT ** 2
    assert fdm["inertia/ixz-slugs_ft2"] * slug_ft2 == pytest.approx(-40.0, rel=1e-9)
    theirs = modes(model.linearize(point))
    ours = modes(linearize(trim(tilted, *CRUISE), tilted))
    assert ours["dutch_roll"]["zeta"] != pytest.approx(
        modes(linearize(trim(params, *CRUISE), params))["dutch_roll"]["zeta"], rel=0.03)
    for mode in ("dutch_roll",):
        for k in ("wn", "zeta"):
            assert theirs[mode][k] == pytest.approx(ours[mode][k], rel=TOLERANCES["modes"])
    assert theirs["roll"]["tau"] == pytest.approx(ours["roll"]["tau"], rel=TOLERANCES["modes"])


@pytest.mark.parametrize("condition", [CRUISE, LANDING], ids=["cruise", "landing"])
def test_trim_and_thrust_match_ours(params, exported, condition):
    fdm = load_exported(exported)
    theirs = jsbsim_model(exported, params).trim(*condition, fdm=fdm)
    ours = trim(params, *condition)
    for q in ("alpha", "elevator", "throttle"):
        assert getattr(theirs, q) == pytest.approx(getattr(ours, q), rel=TOLERANCES["trim"]), q
    assert theirs.residual < 1e-2
    # the thrust JSBSim applies is δT T0 (ρ/ρ0)(1 − u/V0), worked by hand from its own state
    u = fdm["velocities/u-aero-fps"] * M_PER_FT
    rho = fdm["atmosphere/rho-slugs_ft3"] * KG_PER_SLUG / M_PER_FT ** 3
    thrust = theirs.throttle * 600.0 * rho / RHO0 * (1.0 - u / 120.0)
    assert fdm["forces/fbx-external-lbs"] * N_PER_LBF == pytest.approx(thrust, rel=1e-9)
    assert fdm["aimc/throttle"] == pytest.approx(fdm["fcs/throttle-cmd-norm"], abs=1e-12)


@pytest.mark.parametrize("condition", [CRUISE, LANDING], ids=["cruise", "landing"])
def test_modes_match_ours(params, exported, condition):
    rows = {r["quantity"]: r for r in compare(params, exported, *condition,
                                               with_doublets=False)}
    for mode in ("short_period", "phugoid", "dutch_roll"):
        for k in ("wn", "zeta"):
            r = rows[f"{mode} {k}"]
            assert r["jsbsim"] == pytest.approx(r["ours"], rel=TOLERANCES["modes"]), r
    r = rows["roll tau"]
    assert r["jsbsim"] == pytest.approx(r["ours"], rel=TOLERANCES["modes"])
    r = rows["spiral eigenvalue"]
    assert abs(r["jsbsim"] - r["ours"]) <= TOLERANCES["spiral"]
    assert all(r["met"] for r in rows.values())


@pytest.mark.parametrize("condition", [CRUISE, LANDING], ids=["cruise", "landing"])
def test_doublets_match_ours(params, exported, condition):
    result = doublets(params, exported, *condition)
    assert set(result) == {"elevator", "aileron"}
    for d in result.values():
        assert d.time[-1] == pytest.approx(10.0)
        for k, frac in d.rms_fraction.items():
            assert np.sqrt(np.mean(d.ours[k] ** 2)) > 1e-4  # the doublet excites the signal
            assert frac < TOLERANCES["doublet"], (d.surface, k, frac)


def test_surfaces_signs_lag_and_rate_limit(params, exported):
    fdm = load_exported(exported)
    jsbsim_model(exported, params).trim(*CRUISE, fdm=fdm)
    de0 = fdm["fcs/elevator-pos-rad"]
    limit = math.radians(25.0)
    # a small step: the first-order lag of τ = 0.05 s, exp(−t/τ) after 0.2 s
    fdm["fcs/elevator-cmd-norm"] = math.radians(1.0) / limit
    for _ in range(20):
        fdm.run()
    moved = fdm["fcs/elevator-pos-rad"] - de0
    assert moved == pytest.approx(math.radians(1.0) * (1 - math.exp(-4.0)), rel=0.01)
    assert fdm["velocities/q-rad_sec"] < 0.0  # δe > 0, trailing edge down: nose down
    # a large aileron step: rate-limited to 60°/s, and positive δa rolls right
    fdm["fcs/aileron-cmd-norm"] = 0.8
    for _ in range(10):
        fdm.run()
    assert fdm["fcs/left-aileron-pos-rad"] <= math.radians(60.0) * 0.1 + 1e-9
    assert fdm["fcs/left-aileron-pos-rad"] > math.radians(5.0)
    assert fdm["fcs/right-aileron-pos-rad"] == -fdm["fcs/left-aileron-pos-rad"]
    assert fdm["velocities/p-rad_sec"] > 0.0
    # the position limit: a command beyond ±1 stops at the surface's limit
    fdm["fcs/rudder-cmd-norm"] = 3.0
    for _ in range(200):
        fdm.run()
    assert fdm["fcs/rudder-pos-rad"] == pytest.approx(limit, rel=1e-9)


def test_standing_on_the_gear_matches_hand_statics(params, exported):
    # weight shared by moments about the c.g.: nose N = W·0.25/1.45, mains W·1.2/1.45
    fdm = load_exported(exported)
    fdm["ic/h-agl-ft"] = 0.55 / M_PER_FT
    fdm["ic/vt-fps"] = 0.0
    fdm.run_ic()
    for _ in range(500):
        fdm.run()
    W = 200.0 * G0
    nose = W * 0.25 / 1.45 / 12000.0
    main = W * 1.2 / 1.45 / 2 / 20000.0
    height = 0.55 - (main + (nose - main) * 0.25 / 1.45)
    assert fdm["position/h-agl-ft"] * M_PER_FT == pytest.approx(height, abs=2e-3)
    assert fdm["gear/unit[0]/WOW"] == 1 and fdm["gear/unit[1]/WOW"] == 1
    # at rest; JSBSim's friction solver leaves a chatter of a few mm/s at this step
    assert abs(fdm["velocities/u-fps"]) * M_PER_FT < 0.02


def test_bad_arguments_are_refused(params, tmp_path):
    with pytest.raises(TypeError, match="params"):
        export_jsbsim({"mass": 200}, tmp_path)
    for bad in ("", "my uav", "1uav", "../uav", "uav.xml"):
        with pytest.raises(ValueError, match="name"):
            export_jsbsim(params, tmp_path, name=bad)
    with pytest.raises(TypeError, match="name"):
        export_jsbsim(params, tmp_path, name=3)
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    with pytest.raises(ValueError, match="directory"):
        export_jsbsim(params, a_file)
    with pytest.raises(TypeError, match="directory"):
        export_jsbsim(params, 42)
    with pytest.raises(ValueError, match="holds no aircraft"):
        load_exported(tmp_path, "absent")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs file permissions that bind (not root)")
def test_unwritable_directory_is_refused(params, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(ValueError, match=r"directory .* not writable"):
            export_jsbsim(params, locked)
    finally:
        locked.chmod(0o700)


def test_unwritable_directory_is_refused_even_for_root(params, tmp_path, monkeypatch):
    monkeypatch.setattr("aimc.jsbsim.export.os.access", lambda path, mode: False)
    with pytest.raises(ValueError, match=r"directory .* not writable"):
        export_jsbsim(params, tmp_path)
