"""Write an aircraft parameter file's airframe as a JSBSim aircraft.

:func:`export_jsbsim` writes ``DIR/aircraft/NAME/NAME.xml``, a JSBSim model of the aircraft that
:mod:`aimc.uav.dynamics` flies, so that ``jsbsim.FGFDMExec(str(DIR))`` and
``fdm.load_model(NAME)`` load it (or ``FGFDMExec(None)`` with ``set_aircraft_path``: the file
needs nothing outside its own folder; its engine lies in ``DIR/aircraft/NAME/Engines``). The
parameter file itself goes beside it as ``aimc.toml`` (:data:`PARAMS_FILE`), so that the
directory alone flies with that file's design (:class:`aimc.jsbsim.JSBSimModel`). Our
units are SI; the file speaks JSBSim's (ft, in, lbf, slug), converted here with the exact
definitions of the foot, inch, pound-force and pound-mass.

What the file reproduces exactly
--------------------------------
* **Planet.** A ``<planet>`` element replaces JSBSim's rotating WGS84 earth with a sphere of
  :data:`PLANET_RADIUS` (10⁹ m) that does not rotate, whose gravity GM/r² is ``G0`` =
  9.80665 m/s² at sea level: our flat, non-rotating earth to within 8 ppm of gravity at 4 km
  (JSBSim's own earth has g = 9.78 at the equator, centrifugal and Coriolis terms and a local
  frame that turns as the aircraft moves).
* **Mass and inertia.** The mass, Ixx, Iyy, Izz and Ixz of :class:`AircraftParams` (its
  ``inertia`` tensor), written with ``negated_crossproduct_inertia="false"``: ``<ixz>`` is the
  product ∫xz dm (our ``[mass] Ixz``), not JSBSim's default, its negative. The structural
  frame's origin is the centre of gravity (x aft, y right, z up, as JSBSim's structural frame
  is); the aerodynamic reference point AERORP sits ``P_XCG`` ahead of it (0 for a parameter
  file), so that JSBSim's transfer of the aerodynamic moments to the c.g. is ours.
* **Aerodynamics** as body-axis forces X, Y, Z and moments ROLL, PITCH, YAW about AERORP, each a
  JSBSim function of the same terms :func:`aimc.uav.dynamics._aerodynamics` sums: Beard &
  McLain's stall blend σ (with the same clamped exponential), lift ``(1 − σ) CL_lin + σ 2
  sign(α) sin²α cos α``, drag ``CD0 + (1 − σ) CL_lin²/(π e AR) + σ 2 sin²α``, rotated into body
  axes with sin α and cos α; the static moments on sin α and sin β (JSBSim's β is
  atan2(v, √(u² + w²)), so sin β = v/V, ours); rate terms on ``c q/(2V)``, ``b p/(2V)``, ``b
  r/(2V)`` (JSBSim's ``aero/ci2vel``, ``aero/bi2vel`` times the body rates); the surfaces.
  Below 0.5 m/s airspeed the aerodynamics are off, as ours are.
* **Thrust** ``δT T0 (ρ/ρ0) max(0, 1 − u_air/V0)`` along body x through the c.g. as an
  ``<external_reactions>`` force whose magnitude is that function (ρ0 = 1.225 kg/m³, our
  sea-level density). An external force is evaluated after JSBSim's air data of the same step,
  as the aerodynamics are; a thruster is fed from the flight-control system, which runs before
  them and would see the airspeed and density of the step before. JSBSim's trim and
  linearisation need an engine for their throttle axis (``ThtlCmd``): the file has one, an
  electric engine of zero power with a direct thruster (no force), whose throttle
  ``fcs/throttle-cmd-norm`` is the throttle command. The throttle lag is an actuator: the
  lagged throttle (0–1) is the property ``aimc/throttle`` (and the engine's
  ``fcs/throttle-pos-norm``).
* **Surfaces.** ``fcs/elevator-cmd-norm``, ``fcs/aileron-cmd-norm``, ``fcs/rudder-cmd-norm`` in
  [−1, 1] (clipped there) times the surface's limit (rad) drive an actuator each: first-order
  lag 1/τ, rate limit, position limit, to ``fcs/elevator-pos-rad``,
  ``fcs/left-aileron-pos-rad`` (our single δa; ``fcs/right-aileron-pos-rad`` is −δa, for
  display) and ``fcs/rudder-pos-rad``, in our signs: δe > 0 trailing edge down (nose down
  with Cmδe < 0), δa > 0 rolls right with Clδa > 0.

Where JSBSim differs
--------------------
* **Actuators.** JSBSim's actuator discretises the lag with the trapezoidal (Tustin) rule at its
  time step and then limits the rate of its output; ours integrates ``clip((δ_cmd − δ)/τ, ±rate)``
  with the rest of the state (RK4). The two agree while the rate limit does not bind (a step
  of the command below rate × τ, 3° for the shipped surfaces); a larger step is rate-limited
  in both, but JSBSim's lag runs on unlimited behind the limiter, so its surface arrives a
  little later. JSBSim's trim sets the surfaces to their commands directly, as ours does.
* **Landing gear.** BOGEY contacts for the nose (steerable, ``max_steer`` the steering limit,
  ``fcs/steer-cmd-norm``) and the two mains (brake groups LEFT and RIGHT,
  ``fcs/left-brake-cmd-norm``, ``fcs/right-brake-cmd-norm``), and a STRUCTURE contact at the
  tail-strike point. The struts are linear springs and dampers that only push, as ours;
  JSBSim measures the compression along the strut (body z) where ours takes the depth below
  the runway along the vertical, the same for small pitch and roll. The friction differs in
  kind: ours is Coulomb friction smoothed below the slip speed, ``μ F_n v/√(v² + v_s²)``, on
  the rolling and side velocities; JSBSim's rolling friction is ``rolling_friction`` plus the
  brake times (``static_friction`` − ``rolling_friction``) — set here to ``mu_roll`` and
  ``mu_roll + mu_brake``, so that braking is ours — its side force a function of the slip
  angle (a ``CORNERING_COEFF`` table here, ``mu_side`` · s/√(s² + s0²) with s0 the slip
  angle of our slip speed at :data:`CORNERING_SPEED`, 10 m/s), and below about 0.1 ft/s it
  holds the wheels with static friction (Lagrange multipliers) rather than smoothing. The
  tail contact has the main gear's spring and damper and ``mu_side`` as static and dynamic
  friction, as our skid does. Standing still the shipped aircraft settles in JSBSim to the
  c.g. height of the hand statics (0.5115 m) and θ = 0.52° (0.49° by hand, with our vertical
  deflections), but JSBSim's friction solver chatters at a 10 ms step: a few mm/s unbraked
  and, with full brakes, a limit cycle of ±0.2 m/s and θ between 0.13° and 0.92° that creeps
  0.8 m in 10 s (±0.03 m/s at a 2 ms step). Ours, smoothed, stands still.

The file's header comment names the parameter file it came from.
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

from ..uav.atmosphere import G0, RHO0
from ..uav.dynamics import MIN_AIRSPEED
from ..uav.params import P_XCG, POINTS, AircraftParams
from ..uav.trim import stall_speed

#: Exact unit definitions: the international foot and inch (m), the pound-force (N), the
#: pound-mass (kg) and the slug (kg, lbf s²/ft).
M_PER_FT = 0.3048
M_PER_IN = 0.0254
N_PER_LBF = 4.4482216152605
KG_PER_LBM = 0.45359237
KG_PER_SLUG = N_PER_LBF / M_PER_FT
#: Radius (m) of the exported planet: a sphere this large is flat to the aircraft.
PLANET_RADIUS = 1.0e9
#: Ground speed (m/s) at which the side-friction table reproduces our smoothed Coulomb friction.
CORNERING_SPEED = 10.0
#: Our names of the surfaces and JSBSim's position properties.
SURFACES = (("elevator", "fcs/elevator-pos-rad"), ("aileron", "fcs/left-aileron-pos-rad"),
            ("rudder", "fcs/rudder-pos-rad"))
#: JSBSim's trim commands added to a surface's command: its full trim balances the pitching
#: moment with ``fcs/pitch-trim-cmd-norm``.
TRIMS = {"elevator": "fcs/pitch-trim-cmd-norm"}
#: The lagged throttle (0–1).
THROTTLE_PROPERTY = "aimc/throttle"
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
#: The longest aircraft name (its folder's and files' names, the engine's with a suffix).
MAX_NAME = 64


def _num(x: float) -> str:
    """A float as the shortest text that reads back exactly."""
    return repr(float(x))


def _sub(parent: ET.Element, tag: str, text=None, **attrib) -> ET.Element:
    el = ET.SubElement(parent, tag, {k: str(v) for k, v in attrib.items()})
    if text is not None:
        el.text = f" {_num(text) if isinstance(text, float | int) else text} "
    return el


def _xyz(parent: ET.Element, tag: str, xyz, unit: str, **attrib) -> ET.Element:
    el = _sub(parent, tag, unit=unit, **attrib)
    for axis, value in zip("xyz", xyz, strict=True):
        _sub(el, axis, float(value))
    return el


def _structural_in(body_m) -> tuple[float, float, float]:
    """A point given in body axes from the c.g. (m; x forward, y right, z down) in JSBSim's
    structural frame with its origin at the c.g. (in; x aft, y right, z up)."""
    x, y, z = body_m
    return -x / M_PER_IN, y / M_PER_IN, -z / M_PER_IN


# --- JSBSim functions, built as nested elements -------------------------------------------

def _f(op: str, *args) -> ET.Element:
    """A function element ``op`` of ``args``: elements, property names (str) or numbers."""
    el = ET.Element(op)
    for a in args:
        if isinstance(a, ET.Element):
            el.append(a)
        elif isinstance(a, str):
            ET.SubElement(el, "property").text = a
        else:
            ET.SubElement(el, "value").text = _num(a)
    return el


def _function(parent: ET.Element, name: str, body: ET.Element, description: str) -> None:
    fn = _sub(parent, "function", name=name)
    _sub(fn, "description", description)
    fn.append(body)


def _aerodynamics(root: ET.Element, params: AircraftParams) -> None:
    """The aerodynamic functions of :func:`aimc.uav.dynamics._aerodynamics`."""
    a, g = params["aero"], params["geometry"]
    aspect = g["span"] ** 2 / g["wing_area"]
    M = a["stall_sharpness"]
    c0 = math.exp(M * math.radians(a["alpha_stall_deg"]))
    aero = _sub(root, "aerodynamics")
    # the angles JSBSim's trim searches between (its default -5° to 20° straddles the stall
    # and finds no trim): ours, -10° to the first maximum of the lift curve
    limits = _sub(aero, "alphalimits", unit="DEG")
    _sub(limits, "min", -10.0)
    _sub(limits, "max", min(math.degrees(stall_speed(params)[2]), a["alpha_stall_deg"]))
    p = "aero/aimc/"
    alpha, beta = "aero/alpha-rad", "aero/beta-rad"
    _function(aero, p + "on", _f("gt", "velocities/vt-fps", MIN_AIRSPEED / M_PER_FT),
              "1 above our minimum airspeed (0.5 m/s), else 0: aerodynamics on")
    _function(aero, p + "sin-alpha", _f("sin", alpha), "sin(alpha)")
    _function(aero, p + "cos-alpha", _f("cos", alpha), "cos(alpha)")
    _function(aero, p + "sin-beta", _f("sin", beta), "sin(beta) = v/V")
    _function(aero, p + "stall-exp",
              _f("exp", _f("max", -300.0, _f("min", 300.0, _f("product", M, alpha)))),
              "E = exp(M alpha), the exponent clamped to [-300, 300]")
    e1 = _f("quotient", c0, p + "stall-exp")
    e2 = _f("product", c0, p + "stall-exp")
    _function(aero, p + "e1", e1, "e1 = exp(-M (alpha - alpha0)) = c0/E")
    _function(aero, p + "e2", e2, "e2 = exp(M (alpha + alpha0)) = c0 E")
    _function(aero, p + "sigma",
              _f("quotient", _f("sum", 1.0, p + "e1", p + "e2"),
                 _f("product", _f("sum", 1.0, p + "e1"), _f("sum", 1.0, p + "e2"))),
              "Beard & McLain's stall blend (1 + e1 + e2)/((1 + e1)(1 + e2))")
    _function(aero, p + "CL-lin", _f("sum", a["CL0"], _f("product", a["CLalpha"], alpha)),
              "linear lift CL0 + CLalpha alpha")
    plate_lift = _f("product", 2.0, _f("sign", alpha), p + "sin-alpha", p + "sin-alpha",
                    p + "cos-alpha")
    _function(aero, p + "CL",
              _f("sum", _f("product", _f("difference", 1.0, p + "sigma"), p + "CL-lin"),
                 _f("product", p + "sigma", plate_lift)),
              "lift: the linear curve blended into flat-plate lift 2 sign(a) sin^2 a cos a")
    polar = _f("quotient", _f("product", p + "CL-lin", p + "CL-lin"),
               math.pi * a["oswald"] * aspect)
    _function(aero, p + "CD",
              _f("sum", a["CD0"], _f("product", _f("difference", 1.0, p + "sigma"), polar),
                 _f("product", p + "sigma", 2.0, p + "sin-alpha", p + "sin-alpha")),
              "drag: the polar CD0 + CL_lin^2/(pi e AR) blended into flat-plate 2 sin^2 a")
    _function(aero, p + "cq", _f("product", "aero/ci2vel", "velocities/q-rad_sec"), "c q/(2V)")
    _function(aero, p + "bp", _f("product", "aero/bi2vel", "velocities/p-rad_sec"), "b p/(2V)")
    _function(aero, p + "br", _f("product", "aero/bi2vel", "velocities/r-rad_sec"), "b r/(2V)")
    de, da, dr = "fcs/elevator-pos-rad", "fcs/left-aileron-pos-rad", "fcs/rudder-pos-rad"
    sa, ca = p + "sin-alpha", p + "cos-alpha"

    def rot_x(cd, cl):  # body x of drag and lift coefficients: -cd cos a + cl sin a
        return _f("sum", _f("product", -1.0, cd, ca), _f("product", cl, sa))

    def rot_z(cd, cl):  # body z: -cd sin a - cl cos a
        return _f("sum", _f("product", -1.0, cd, sa), _f("product", -1.0, cl, ca))

    def lin(*terms):  # sum of coefficient × variable
        return _f("sum", *[_f("product", k, v) for k, v in terms])

    cx = _f("sum", rot_x(p + "CD", p + "CL"),
            _f("product", _f("sum", _f("product", -a["CDq"], ca), _f("product", a["CLq"], sa)),
               p + "cq"),
            _f("product", _f("sum", _f("product", -a["CDde"], ca),
                             _f("product", a["CLde"], sa)), de))
    cz = _f("sum", rot_z(p + "CD", p + "CL"),
            _f("product", _f("sum", _f("product", -a["CDq"], sa),
                             _f("product", -a["CLq"], ca)), p + "cq"),
            _f("product", _f("sum", _f("product", -a["CDde"], sa),
                             _f("product", -a["CLde"], ca)), de))
    cy = _f("sum", a["CY0"], lin((a["CYbeta"], p + "sin-beta"), (a["CYp"], p + "bp"),
                                 (a["CYr"], p + "br"), (a["CYda"], da), (a["CYdr"], dr)))
    cl = _f("sum", a["Cl0"], lin((a["Clbeta"], p + "sin-beta"), (a["Clp"], p + "bp"),
                                 (a["Clr"], p + "br"), (a["Clda"], da), (a["Cldr"], dr)))
    cm = _f("sum", a["Cm0"], lin((a["Cmalpha"], sa), (a["Cmq"], p + "cq"), (a["Cmde"], de)))
    cn = _f("sum", a["Cn0"], lin((a["Cnbeta"], p + "sin-beta"), (a["Cnp"], p + "bp"),
                                 (a["Cnr"], p + "br"), (a["Cnda"], da), (a["Cndr"], dr)))
    qs = ("aero/qbar-psf", "metrics/Sw-sqft", p + "on")
    for axis, coeff, ref, what in (
            ("X", cx, (), "body x force (lbf, forward)"),
            ("Y", cy, (), "body y force (lbf, right)"),
            ("Z", cz, (), "body z force (lbf, down)"),
            ("ROLL", cl, ("metrics/bw-ft",), "rolling moment (lbf ft, right wing down)"),
            ("PITCH", cm, ("metrics/cbarw-ft",), "pitching moment (lbf ft, nose up)"),
            ("YAW", cn, ("metrics/bw-ft",), "yawing moment (lbf ft, nose right)")):
        ax = _sub(aero, "axis", name=axis)
        _function(ax, f"aero/aimc/{axis.lower()}", _f("product", *qs, *ref, coeff), what)


def _mass(root: ET.Element, params: AircraftParams) -> None:
    I = params.inertia  # noqa: E741 — the inertia tensor, kg m², body axes
    mb = _sub(root, "mass_balance", negated_crossproduct_inertia="false")
    root.insert(list(root).index(mb), ET.Comment(
        " ixz is the product of inertia +∫xz dm (negated_crossproduct_inertia=false); "
        "JSBSim's inertia/ixz-slugs_ft2 shows the tensor element, its negative "))
    slug_ft2 = KG_PER_SLUG * M_PER_FT ** 2
    for tag, value in (("ixx", I[0, 0]), ("iyy", I[1, 1]), ("izz", I[2, 2]), ("ixy", 0.0),
                       ("ixz", -I[0, 2]), ("iyz", 0.0)):
        _sub(mb, tag, float(value) / slug_ft2, unit="SLUG*FT2")
    _sub(mb, "emptywt", params.mass / KG_PER_LBM, unit="LBS")
    _xyz(mb, "location", (0.0, 0.0, 0.0), "IN", name="CG")


def _metrics(root: ET.Element, params: AircraftParams) -> None:
    g = params["geometry"]
    m = _sub(root, "metrics")
    _sub(m, "wingarea", g["wing_area"] / M_PER_FT ** 2, unit="FT2")
    _sub(m, "wingspan", g["span"] / M_PER_FT, unit="FT")
    _sub(m, "chord", g["chord"] / M_PER_FT, unit="FT")
    for tag in ("htailarea", "vtailarea"):
        _sub(m, tag, 0.0, unit="FT2")
    for tag in ("htailarm", "vtailarm"):
        _sub(m, tag, 0.0, unit="FT")
    xcg = float(params.vector()[P_XCG])  # c.g. this far (m) behind the reference point
    _xyz(m, "location", _structural_in((xcg, 0.0, 0.0)), "IN", name="AERORP")
    _xyz(m, "location", (0.0, 0.0, 0.0), "IN", name="EYEPOINT")
    _xyz(m, "location", (0.0, 0.0, 0.0), "IN", name="VRP")


def _cornering_table(contact: ET.Element, mu_side: float, slip_speed: float) -> None:
    """Side-force coefficient against slip angle (deg): mu_side s/√(s² + s0²)."""
    s0 = math.degrees(math.atan(slip_speed / CORNERING_SPEED))
    table = _sub(contact, "table", name="CORNERING_COEFF", type="internal")
    slips = sorted({0.0, *[k * s0 for k in (0.25, 0.5, 1, 2, 4, 8, 16)], 45.0, 90.0})
    slips = [s for s in slips if s <= 90.0]
    rows = [(-s, -mu_side * s / math.hypot(s, s0)) for s in reversed(slips) if s > 0]
    rows += [(s, mu_side * s / math.hypot(s, s0)) for s in slips]
    data = "\n".join(f"{_num(s)} {_num(c)}" for s, c in rows)
    _sub(table, "tableData", f"\n{data}\n")


def _gear(root: ET.Element, params: AircraftParams) -> None:
    gear = params["gear"]
    lbf_ft = N_PER_LBF / M_PER_FT  # N/m per lbf/ft (and N s/m per lbf s/ft)
    gr = _sub(root, "ground_reactions")
    names = {"nose": "NOSE", "left_main": "LEFT_MAIN", "right_main": "RIGHT_MAIN",
             "tail": "TAIL"}
    for point in POINTS:
        kind = "STRUCTURE" if point == "tail" else "BOGEY"
        c = _sub(gr, "contact", type=kind, name=names[point])
        _xyz(c, "location", _structural_in(gear[point]), "IN")
        nose = point == "nose"
        k, d = ((gear["nose_stiffness"], gear["nose_damping"]) if nose else
                (gear["main_stiffness"], gear["main_damping"]))
        if point == "tail":
            _sub(c, "static_friction", gear["mu_side"])
            _sub(c, "dynamic_friction", gear["mu_side"])
        else:
            brake = 0.0 if nose else gear["mu_brake"]
            _sub(c, "static_friction", gear["mu_roll"] + brake)
            _sub(c, "dynamic_friction", gear["mu_side"])
            _sub(c, "rolling_friction", gear["mu_roll"])
        _sub(c, "spring_coeff", k / lbf_ft, unit="LBS/FT")
        _sub(c, "damping_coeff", d / lbf_ft, unit="LBS/FT/SEC")
        if point != "tail":
            _sub(c, "max_steer", gear["nose_steer_limit_deg"] if nose else 0.0, unit="DEG")
            _sub(c, "brake_group", {"nose": "NONE", "left_main": "LEFT",
                                    "right_main": "RIGHT"}[point])
            _sub(c, "retractable", 0)
            _cornering_table(c, gear["mu_side"], gear["slip_speed"])


def _propulsion(root: ET.Element, params: AircraftParams, engine_file: str) -> None:
    prop = _sub(root, "propulsion")
    eng = _sub(prop, "engine", file=engine_file)
    th = _sub(eng, "thruster", file=f"{engine_file}_direct")
    _xyz(th, "location", (0.0, 0.0, 0.0), "IN")
    orient = _sub(th, "orient", unit="DEG")
    for axis in ("roll", "pitch", "yaw"):
        _sub(orient, axis, 0.0)
    pr = params["propulsion"]
    ext = _sub(root, "external_reactions")
    force = _sub(ext, "force", name="aimc-thrust", frame="BODY")
    rho0 = RHO0 / (KG_PER_SLUG / M_PER_FT ** 3)  # slug/ft³
    v0 = pr["zero_thrust_speed"] / M_PER_FT  # ft/s
    t0 = pr["static_thrust"] / N_PER_LBF  # lbf
    fn = _sub(force, "function")
    _sub(fn, "description", "thrust (lbf): dT T0 (rho/rho0) max(0, 1 - u_air/V0)")
    fn.append(_f("product", t0, THROTTLE_PROPERTY,
                 _f("quotient", "atmosphere/rho-slugs_ft3", rho0),
                 _f("max", 0.0, _f("difference", 1.0,
                                   _f("quotient", "velocities/u-aero-fps", v0)))))
    _xyz(force, "location", (0.0, 0.0, 0.0), "IN")
    _xyz(force, "direction", (1.0, 0.0, 0.0), "IN")


def _flight_control(root: ET.Element, params: AircraftParams) -> None:
    s, pr = params["surfaces"], params["propulsion"]
    fcs = _sub(root, "flight_control", name="aimc")
    ch = _sub(fcs, "channel", name="surfaces")
    for name, out in SURFACES:
        lim = math.radians(s[f"{name}_limit_deg"])
        norm = f"fcs/{name}-cmd-norm"
        if name in TRIMS:  # the command plus JSBSim's trim command, clipped to [-1, 1]
            total = _sub(ch, "summer", name=f"fcs/aimc/{name}-cmd-total")
            _sub(total, "input", norm)
            _sub(total, "input", TRIMS[name])
            clip = _sub(total, "clipto")
            _sub(clip, "min", -1.0)
            _sub(clip, "max", 1.0)
            norm = f"fcs/aimc/{name}-cmd-total"
        cmd = _sub(ch, "pure_gain", name=f"fcs/aimc/{name}-cmd-rad")
        _sub(cmd, "description", f"{name} command (rad): the normalised command clipped to "
                                 f"[-1, 1] times the limit")
        _sub(cmd, "input", norm)
        _sub(cmd, "gain", lim)
        clip = _sub(cmd, "clipto")
        _sub(clip, "min", -lim)
        _sub(clip, "max", lim)
        act = _sub(ch, "actuator", name=f"fcs/aimc/{name}-actuator")
        _sub(act, "input", f"fcs/aimc/{name}-cmd-rad")
        _sub(act, "lag", 1.0 / s[f"{name}_tau"])
        _sub(act, "rate_limit", math.radians(s[f"{name}_rate_deg_s"]))
        clip = _sub(act, "clipto")
        _sub(clip, "min", -lim)
        _sub(clip, "max", lim)
        _sub(act, "output", out)
    right = _sub(ch, "pure_gain", name="fcs/aimc/right-aileron")
    _sub(right, "input", "fcs/left-aileron-pos-rad")
    _sub(right, "gain", -1.0)
    _sub(right, "output", "fcs/right-aileron-pos-rad")
    ch = _sub(fcs, "channel", name="throttle")
    cmd = _sub(ch, "pure_gain", name="aimc/throttle-cmd")
    _sub(cmd, "input", "fcs/throttle-cmd-norm")
    _sub(cmd, "gain", 1.0)
    clip = _sub(cmd, "clipto")
    _sub(clip, "min", 0.0)
    _sub(clip, "max", 1.0)
    act = _sub(ch, "actuator", name=THROTTLE_PROPERTY)
    _sub(act, "description", "the engine's first-order lag; the lagged throttle (0-1)")
    _sub(act, "input", "aimc/throttle-cmd")
    _sub(act, "lag", 1.0 / pr["throttle_tau"])
    _sub(act, "output", "fcs/throttle-pos-norm")


def _planet(root: ET.Element) -> None:
    pl = _sub(root, "planet", name="aimc-flat")
    radius_ft = PLANET_RADIUS / M_PER_FT
    _sub(pl, "semimajor_axis", radius_ft, unit="FT")
    _sub(pl, "semiminor_axis", radius_ft, unit="FT")
    _sub(pl, "rotation_rate", 0.0, unit="RAD/SEC")
    _sub(pl, "GM", G0 * PLANET_RADIUS ** 2 / M_PER_FT ** 3, unit="FT3/SEC2")
    _sub(pl, "J2", 0.0)


def _check_directory(directory) -> Path:
    if not isinstance(directory, str | os.PathLike):
        raise TypeError(f"directory must be a path (str or pathlib.Path); got "
                        f"{type(directory).__name__}")
    d = Path(directory)
    try:
        if d.exists() and not d.is_dir():
            raise ValueError(f"directory {str(d)!r} exists and is not a directory")
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"directory {str(d)!r} cannot be created: {exc.strerror}") from None
    if not os.access(d, os.W_OK | os.X_OK):
        raise ValueError(f"directory {str(d)!r} is not writable")
    return d


def _write(path: Path, root: ET.Element, header: str) -> None:
    ET.indent(root, space="  ")
    body = ET.tostring(root, encoding="unicode")
    comment = header.replace("--", "- -")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f'<?xml version="1.0"?>\n<!--\n{comment}\n-->\n{body}\n',
                        encoding="utf-8")
    except OSError as exc:  # a file where a folder must go, a full disk
        raise ValueError(f"directory: cannot write {str(path)!r}: {exc.strerror}") from None


def export_jsbsim(params: AircraftParams, directory, name: str = "uav200") -> Path:
    """Write ``params`` as the JSBSim aircraft ``directory/aircraft/NAME/NAME.xml``.

    Parameters
    ----------
    params : AircraftParams
        The aircraft (:func:`aimc.uav.load_params`).
    directory : str or pathlib.Path
        JSBSim's root folder (created if missing): ``jsbsim.FGFDMExec(str(directory))`` then
        ``load_model(name)`` loads the aircraft. Its engine files go to
        ``directory/aircraft/NAME/Engines/``; existing files of those names are replaced.
    name : str, default "uav200"
        The aircraft's name: a simple identifier (letters, digits, underscores, not starting
        with a digit).

    Returns
    -------
    pathlib.Path
        The aircraft file written.

    Raises
    ------
    TypeError
        If ``params`` is not an AircraftParams, ``name`` not a str or ``directory`` not a path.
    ValueError
        If ``name`` is not a simple identifier, or ``directory`` is not a directory, cannot be
        created or is not writable.

    Examples
    --------
    >>> import tempfile
    >>> from aimc.jsbsim.model import load_fdm
    >>> from aimc.uav import load_params
    >>> root = tempfile.mkdtemp()
    >>> export_jsbsim(load_params(), root).name
    'uav200.xml'
    >>> fdm = load_fdm(root, "uav200")  # jsbsim.FGFDMExec(root).load_model("uav200"), quiet
    >>> round(fdm["metrics/Sw-sqft"] * 0.3048 ** 2, 2)  # the wing area (m²)
    3.11
    """
    if not isinstance(params, AircraftParams):
        raise TypeError(f"params must be an AircraftParams (from aimc.uav.load_params); got "
                        f"{type(params).__name__}")
    if not isinstance(name, str):
        raise TypeError(f"name must be a str; got {type(name).__name__}")
    if not _NAME.match(name) or len(name) > MAX_NAME:
        raise ValueError(f"name must be a simple identifier (letters, digits and underscores, "
                         f"not starting with a digit) of at most {MAX_NAME} characters; got "
                         f"{name!r}")
    root_dir = _check_directory(directory)
    folder = root_dir / "aircraft" / name
    engine_file = f"{name}_engine"
    source = params.source or "an aimc parameter set"
    header = (f"  {name}: a JSBSim model of the aircraft of {source},\n"
              f"  written by aimc.jsbsim.export_jsbsim (aimc's 6-DOF model in JSBSim's terms; "
              f"see that\n  module's docstring for what is reproduced and what JSBSim does "
              f"differently).\n  Units: JSBSim's (ft, in, lbf, slug); the structural origin "
              f"is the centre of gravity.")
    root = ET.Element("fdm_config", name=name, version="2.0", release="ALPHA")
    fh = _sub(root, "fileheader")
    _sub(fh, "author", "aimc")
    _sub(fh, "description", f"aimc aircraft from {source}")
    _planet(root)
    _metrics(root, params)
    _mass(root, params)
    _gear(root, params)
    _propulsion(root, params, engine_file)
    _flight_control(root, params)
    _aerodynamics(root, params)
    engine = ET.Element("electric_engine", name=engine_file)
    _sub(engine, "power", 0.0, unit="WATTS")
    _write(folder / "Engines" / f"{engine_file}.xml", engine,
           f"  The engine of {name}: zero power, for JSBSim's throttle axis; the thrust is the "
           f"\n  external force aimc-thrust of {name}.xml.")
    _write(folder / "Engines" / f"{engine_file}_direct.xml", ET.Element("direct", name="direct"),
           f"  The thruster of {name}'s engine: direct (thrust as the engine gives it, none).")
    path = folder / f"{name}.xml"
    _write(path, root, header)
    try:
        (folder / PARAMS_FILE).write_text(params_toml(params), encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"directory {str(directory)!r}: cannot write {PARAMS_FILE} there: "
                         f"{exc}") from None
    return path


#: The parameter file an export came from, written beside its XML (``aimc.toml``):
#: :class:`~aimc.jsbsim.JSBSimModel` reads it, so that an exported directory flies with that
#: file's design, track, sensors and true pitch-rate gain.
PARAMS_FILE = "aimc.toml"


def params_toml(params: AircraftParams) -> str:
    """The parameter file of ``params`` as TOML text (every key, the optional ones with the
    values they took), which :func:`aimc.uav.parse_params` reads back to the same values."""
    lines = [f"# The aimc parameter file of this JSBSim aircraft (from {params.source or '?'})."]
    for section, keys in params.values.items():
        lines.append(f"\n[{section}]")
        for key, value in keys.items():
            text = ("[" + ", ".join(repr(float(v)) for v in value) + "]"
                    if isinstance(value, (list, tuple)) else repr(float(value)))
            lines.append(f"{key} = {text}")
    return "\n".join(lines) + "\n"
