"""The autopilot's loops, designed from the aircraft's linear models (paper Figure 5).

Longitudinal cascade: height → pitch angle → pitch rate → elevator. The inner pitch-rate loop
is IMC or AIMC (or a Ziegler–Nichols PID baseline) on the internal model ``Gm = −q/δe`` (eq. 35)
taken at the *nominal* condition (cruise, 4000 m, 50 m/s) — a different condition from the
landing, so fixed IMC faces the mismatch the paper's adaptation is meant to remove. The
*landing* condition is the track's steep descent in still air (:func:`landing_condition`).
The outer pitch and height loops are PID tuned by the Ziegler–Nichols closed-loop rule, with
the ultimate points computed (:func:`aimc.ziegler_nichols`, exact phase crossover) on the
*landing* condition's linear model with the inner loops closed as designed (the paper's choice
for these two loops). They use the method's "no overshoot" row (kp = 0.2 Ku, ti = Pu/2,
td = Pu/3): with the 1942 row (0.6 Ku) the two cascaded loops, designed a quarter-decay
apart, fell into a height limit cycle of ±7 m as soon as the pitch-rate loop differed from its
design.

The loops the paper leaves open are tuned for robustness rather than by Ziegler–Nichols, whose
quarter-decay tuning made them oscillate (the speed loop chattered between idle and full
throttle on the sensor noise; the lateral loops diverged through the Dutch roll):

* ground speed by throttle: SIMC PI (Skogestad 2003) on the speed response with the flight path
  held, V/δT = X_T/(s − X_V), with the engine lag and the delay lumped into an FOPTD by the half
  rule, and a smooth τc = 3 s;
* roll: proportional bank control with roll-rate damping, placing the poles of the
  one-degree-of-freedom roll mode φ/δa = L_δa/(s(s − L_p)) at ωn = 5 rad/s, ζ = 0.7;
* course: a PI on the coordinated turn χ̇ = (g/V) φ with a crossover at 0.5 rad/s, ten times
  below the roll loop, and ti = 4/ωc;
* cross-track: proportional, ẏ = V χ, with a crossover at 0.2 rad/s;
* a yaw damper on the washed-out yaw rate whose gain raises the Dutch-roll damping of the
  lateral model to 0.5;
* the flare's sink rate by the pitch command (:mod:`aimc.autoland.flare`), on the landing
  model's ḣ/θ_cmd with the pitch loops closed and the measured sink's low-pass. That model is
  nearly a constant gain, close to the airspeed (the flight path follows the pitch), from 0.3
  to 3 rad/s, with the pitch loop's resonance above; so the loop is integral-dominant: a PI
  with ti = 1/(2ωc) and kp placing the crossover at ωc =
  :attr:`~aimc.autoland.flare.Flare.sink_crossover` (|C(jωc) P(jωc)| = 1), and a feed-forward
  of the sink command's change through the model's inverse gain at the command's own
  frequency 1/τ_f, so that the loop only corrects what the feed-forward misses; in flight
  both are scheduled by V_land / V, as the model's gain follows the airspeed
  (:attr:`~aimc.autoland.flare.Flare.sink_schedule`). A
  Ziegler–Nichols rule does not apply: the model's only phase crossover is the pitch loop's,
  near 6 rad/s, far above where the flare works. The flare's pitch command passes a notch
  (:func:`pitch_prefilter`) that cancels the closed pitch loop's resonance (on the shipped UAV
  ωn = 3.1 rad/s, ζ = 0.30: a step of pitch command overshoots by 46 %) and puts in its place
  a pair of the same frequency damped at :data:`PREFILTER_DAMPING` (overshoot 3 %), if the
  resonance lies at least :data:`PREFILTER_SEPARATION` times above the sink-rate loop's
  crossover; the sink-rate loop is placed on the model with the notch (gain margin 6.4
  instead of 2.4 at the default crossover of 1 rad/s).

The longitudinal loop models include the control surfaces' first-order lags and a digital delay
of 1.5 control periods (half a period of zero-order hold plus one period of computation — a
margin: :func:`~aimc.autoland.fly` applies each command in the period it is computed); delays
enter the rational models as second-order Padé approximations. The lateral gains come from the
delay-free formulas above. In the internal model the elevator's lag
τe is represented by a dead time τe (the two agree in gain and phase well below 1/τe, where the
pitch-rate loop works), rounded to whole samples, which keeps it a four-parameter ARX model,
``Gm(s) = −q/δe · e^{−τe s}``.
Derivative terms are filtered with τf = max(td/10, dt).

The aircraft is a parameter file (our flight model: :func:`~aimc.uav.trim` and
:func:`~aimc.uav.linearize`) or any *flight model* with the same few members — ``trim(airspeed,
gamma, altitude)`` giving a :class:`~aimc.uav.TrimPoint`, ``linearize(point)`` giving a
:class:`~aimc.uav.LinearModel` in our variables and SI units, ``airframe``
(:class:`~aimc.uav.airframe.Airframe`), ``elevator_tau`` and ``engine_tau`` (s) and ``nominal``
(the internal model's condition, the keyword arguments of ``trim``). A JSBSim aircraft is one
(:class:`aimc.jsbsim.JSBSimModel`): its loops are then designed from JSBSim's own trim and
linearisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from .. import _checks
from ..design.continuous import design_imc
from ..design.pid_rules import PIDGains, ZieglerNicholsGains, simc_pi, ziegler_nichols
from ..models.arx import ARX
from ..models.process import DelayedTF
from ..uav.airframe import Airframe
from ..uav.atmosphere import G0
from ..uav.params import AircraftParams, load_params
from ..uav.trim import LinearModel, TrimPoint, linearize, trim
from .flare import Flare
from .flare_placement import FlareTouchdown, flare_touchdown
from .track import StandardTrack

NOMINAL = {"airspeed": 50.0, "gamma": 0.0, "altitude": 4000.0}  # cruise (Table 1)
#: Height (m) at which the landing condition is trimmed: on Table 2's steep segment.
LANDING_ALTITUDE = 50.0
DERIVATIVE_N = 10.0
#: The Ziegler–Nichols row for the pitch and height loops
#: (see :data:`aimc.design.pid_rules.ZIEGLER_NICHOLS`)
OUTER_RULE = "pid-no-overshoot"
SPEED_TAU_C = 3.0  # s
ROLL_WN, ROLL_ZETA = 5.0, 0.7
COURSE_WC = 0.5  # rad/s
TRACK_WC = 0.2  # rad/s
#: The shallow segment's pitch feed-forward is trimmed at this fraction of its height.
SHALLOW_TRIM_FRACTION = 2.0 / 3.0
#: Damping ratio of the pole pair that :func:`pitch_prefilter` puts in place of the pitch
#: loop's resonance.
PREFILTER_DAMPING = 1.0 / math.sqrt(2.0)
#: The notch is put on the flare's pitch command only if the pitch loop's resonance lies at
#: least this many times above the sink-rate loop's crossover: nearer, it would reshape the loop
#: it is meant to leave alone (JSBSim's c172x: 1.09 rad/s against the crossover of 1 rad/s, where
#: the notch made the sink-rate PI 2.6 times stronger and some light-turbulence landings floated
#: a kilometre down the runway; the shipped UAV: 3.15 rad/s).
PREFILTER_SEPARATION = 2.0


class OwnModel:
    """Our flight model of a parameter file as a *flight model* for :func:`design_autopilot`
    (the module docstring): :func:`~aimc.uav.trim`, :func:`~aimc.uav.linearize`, the
    parameter file's airframe and lags, and Table 1's cruise as the nominal condition."""

    nominal = NOMINAL

    def __init__(self, params: AircraftParams):
        self.params = params
        self.name = params.source
        self.airframe = Airframe.from_params(params)
        self.elevator_tau = params["surfaces"]["elevator_tau"]
        self.engine_tau = params["propulsion"]["throttle_tau"]

    def trim(self, airspeed: float, gamma: float, altitude: float) -> TrimPoint:
        return trim(self.params, airspeed, gamma, altitude)

    def linearize(self, point: TrimPoint) -> LinearModel:
        return linearize(point, self.params)

    def default_track(self) -> StandardTrack:
        """Table 2's track."""
        return StandardTrack()


def flight_model(aircraft):
    """``aircraft`` as a flight model: an AircraftParams becomes :class:`OwnModel`, anything
    with the members of the module docstring is taken as it is, None is the shipped file."""
    if aircraft is None:
        aircraft = load_params()
    if isinstance(aircraft, AircraftParams):
        return OwnModel(aircraft)
    missing = [m for m in ("trim", "linearize", "airframe", "elevator_tau", "engine_tau",
                           "nominal") if not hasattr(aircraft, m)]
    if missing:
        raise TypeError(f"params must be an AircraftParams or a flight model (such as "
                        f"aimc.jsbsim.JSBSimModel) with trim, linearize, airframe, elevator_tau, "
                        f"engine_tau and nominal; {type(aircraft).__name__} lacks "
                        f"{', '.join(missing)}")
    return aircraft


@dataclass(frozen=True, eq=False)
class AutopilotDesign:
    """Everything the autopilot needs, computed once from the parameter file.

    Attributes
    ----------
    dt : float
        Control period (s).
    lam_q : float
        Filter time constant of the pitch-rate IMC (s).
    nominal, landing : TrimPoint
        The internal model's condition and the landing condition.
    gm_nominal : DelayedTF
        Continuous ``−q/δe`` at the nominal condition (eq. 35, positive gain).
    arx_nominal : ARX
        Its zero-order-hold discretisation at dt: the IMC/AIMC internal model.
    pitch, height : ZieglerNicholsGains
        The paper's outer loops; ``inner_pid`` the PID baseline of the pitch-rate loop.
    speed, roll, course, track : PIDGains
        The loops the paper leaves open.
    flare : Flare
        The flare's settings (used when a landing is flown with ``flare=True``).
    sink : PIDGains
        The flare's sink-rate loop: pitch command (rad) per sink-rate error (m/s).
    sink_feed_forward : float
        Pitch command (rad) per m/s of the sink command's decrease since the flare began.
    flare_touchdown : FlareTouchdown
        The flare flown on the linear model from the shallow segment
        (:func:`~aimc.autoland.flare_placement.flare_touchdown`): its duration, touchdown sink
        and the glide path's offset.
    airframe : Airframe
        The aircraft's surfaces, gear and stall speed (:mod:`aimc.uav.airframe`).
    theta_ff : dict
        The pitch feed-forward (rad) per segment of the track, ``"level"``, ``"steep"``,
        ``"shallow"``: still-air trims at its ground speed (as airspeed) — level flight at the
        arrival height, the landing condition, and the shallow slope at
        :data:`SHALLOW_TRIM_FRACTION` of the shallow segment's height.
    source : str
        The flight model the design was made on (a parameter file, or a JSBSim model).
    flare_prefilter : control.TransferFunction or None
        The notch on the flare's pitch command (:func:`pitch_prefilter`); None without it
        (:attr:`~aimc.autoland.flare.Flare.pitch_prefilter` off).
    yaw_damper : float
        Rudder per (washed-out) yaw rate, δr = k_r r (rad per rad/s).
    model_mismatch : float
        The pitch-rate gain |q/δe(jω)| at the loop bandwidth ω = 1/λ0 of the landing
        condition's linear model over the internal model's (both the short-period
        approximation): how far off the internal model is on the approach, as the design's own
        linear models see it (the UAV: 0.86; JSBSim's c172x, its internal model at 100 kt:
        0.48). The autopilot's AIMC starts from a looser prior where it is far from 1
        (:data:`~aimc.autoland.autopilot.MISMATCH_LIMIT`).
    loop_models : dict
        The rational plant models the Ziegler–Nichols rule was applied to (``"pitch"``: θ per
        θ-loop output with the pitch-rate loop closed; ``"height"``: h per height-loop output
        with the pitch loops closed; ``"inner"``: the internal model with the sampling delay),
        for checking the ultimate points with any frequency-response tool; ``"climb"``: ḣ per
        pitch command with the pitch loops closed, the measured sink's low-pass and the
        notch (:attr:`flare_prefilter`, where there is one), the sink-rate loop's plant.
    """

    dt: float
    lam_q: float
    nominal: TrimPoint
    landing: TrimPoint
    gm_nominal: DelayedTF
    arx_nominal: ARX
    inner_pid: ZieglerNicholsGains
    pitch: ZieglerNicholsGains
    height: ZieglerNicholsGains
    speed: PIDGains
    roll: PIDGains
    course: PIDGains
    track: PIDGains
    yaw_damper: float
    loop_models: dict
    flare: Flare
    sink: PIDGains
    sink_feed_forward: float
    flare_touchdown: FlareTouchdown
    airframe: Airframe
    theta_ff: dict
    source: str = ""
    flare_prefilter: control.TransferFunction | None = None
    model_mismatch: float = 1.0

    def as_dict(self) -> dict:
        """Gains for the report."""
        out = {"source": self.source, "dt": self.dt, "lam_q": self.lam_q,
               "yaw_damper": self.yaw_damper, "theta_ff": dict(self.theta_ff),
               "model_mismatch": self.model_mismatch,
               "sink_feed_forward": self.sink_feed_forward,
               "flare_touchdown": dict(vars(self.flare_touchdown)),
               "gm_nominal": {"num": self.gm_nominal.num.tolist(),
                              "den": self.gm_nominal.den.tolist()},
               "arx_nominal": {"a": self.arx_nominal.a.tolist(), "b": self.arx_nominal.b.tolist(),
                               "nk": self.arx_nominal.nk}}
        out["flare"] = dict(vars(self.flare))
        pf = self.flare_prefilter
        out["flare_prefilter"] = (None if pf is None else
                                  {"num": np.ravel(pf.num[0][0]).tolist(),
                                   "den": np.ravel(pf.den[0][0]).tolist()})
        for name in ("inner_pid", "pitch", "height", "speed", "roll", "course", "track", "sink"):
            g = getattr(self, name)
            out[name] = {"kp": g.kp, "ti": g.ti, "td": g.td, "tau_f": g.tau_f}
            if isinstance(g, ZieglerNicholsGains):
                out[name].update(ku=g.ku, pu=g.pu)
        return out


def _delay(tau: float) -> control.TransferFunction:
    return control.tf(*control.pade(tau, 2))


def _tf(lin_A, lin_B, out_row, in_col) -> control.TransferFunction:
    C = np.zeros((1, lin_A.shape[0]))
    C[0, out_row] = 1.0
    return control.ss2tf(control.ss(lin_A, lin_B[:, [in_col]], C, 0.0))


def _zn(G: control.TransferFunction, dt: float, kind: str = "pid") -> ZieglerNicholsGains:
    """Ziegler–Nichols on a rational loop model (its delays already in Padé form)."""
    G = control.minreal(G, tol=1e-9, verbose=False)
    gains = ziegler_nichols(DelayedTF(G, 0.0), kind=kind)
    if gains.td > 0:
        gains = ZieglerNicholsGains(kp=gains.kp, ti=gains.ti, td=gains.td,
                                    tau_f=max(gains.td / DERIVATIVE_N, dt), ku=gains.ku,
                                    pu=gains.pu)
    return gains


def _closed(G_open_out, G_y, C):
    """Output of interest per reference when ``C`` closes the loop around ``G_y``:
    ``G_open_out C / (1 + C G_y)``."""
    return control.minreal(G_open_out * C / (1 + C * G_y), tol=1e-9, verbose=False)


def _output_tf(A, B, C_row, in_col) -> control.TransferFunction:
    """Output ``C_row · x`` per input ``in_col``."""
    return control.ss2tf(control.ss(A, B[:, [in_col]], np.atleast_2d(C_row), 0.0))


def pitch_prefilter(pitch_loop: control.TransferFunction,
                    damping: float = PREFILTER_DAMPING,
                    above: float = 0.0) -> control.TransferFunction | None:
    """The notch F(s) = (s² + 2ζ ωn s + ωn²) / (s² + 2ζ_d ωn s + ωn²) whose zeros cancel the
    resonance of the closed pitch loop ``pitch_loop`` (θ per θ command): the pole pair nearest
    the peak of |θ/θ_cmd(jω)|, of natural frequency ωn and damping ζ, replaced by a pair of the
    same frequency damped at ``damping`` ζ_d (unit DC gain). None if the resonance is already
    damped at least as much, or the loop has no complex pole pair (nothing to cancel), or its
    ωn is below ``above`` (rad/s)."""
    if not isinstance(pitch_loop, control.TransferFunction) or pitch_loop.ninputs != 1 \
            or pitch_loop.noutputs != 1:
        raise TypeError(f"pitch_loop must be a single-input single-output "
                        f"control.TransferFunction; got {type(pitch_loop).__name__}")
    if not pitch_loop.isctime():
        raise ValueError("pitch_loop must be a continuous-time transfer function; got one "
                         f"sampled at {pitch_loop.dt}")
    damping = _checks.in_range("damping", damping, 0.0, 10.0, low_open=True)
    above = _checks.in_range("above", above, 0.0, 1e6)
    poles = np.asarray(pitch_loop.poles())
    if not np.all(np.isfinite(poles)) or np.any(poles.real >= 0.0):
        raise ValueError("pitch_loop must be a stable closed loop (every pole in the left "
                         "half-plane)")
    w = np.logspace(-2, 3, 4000)
    peak = w[int(np.argmax(np.abs(pitch_loop(1j * w))))]
    pairs = poles[poles.imag > 1e-9]
    if pairs.size == 0:
        return None
    pole = pairs[np.argmin(np.abs(pairs - 1j * peak))]
    wn, zeta = float(abs(pole)), float(-pole.real / abs(pole))
    if zeta >= damping or wn < above:
        return None
    return control.tf([1.0, 2.0 * zeta * wn, wn**2], [1.0, 2.0 * damping * wn, wn**2])


def _sink_loop(model: control.TransferFunction, crossover: float) -> PIDGains:
    """The flare's PI on ḣ per pitch command: ti = 1/(2ωc), kp such that the loop gain is 1 at
    ωc = ``crossover``."""
    ti = 0.5 / crossover
    shape = abs(1.0 + 1.0 / (1j * crossover * ti))  # |C(jωc)| / kp
    return PIDGains(kp=1.0 / (shape * float(abs(model(1j * crossover)))), ti=ti)


def _longitudinal(lin: LinearModel):
    """(A, B) of [V, α, q, θ, h] with ḣ = V (θ − α); inputs [δe, δT]."""
    A4, B4 = lin.longitudinal
    V = lin.trim.airspeed
    A = np.zeros((5, 5))
    A[:4, :4] = A4
    A[4, 1], A[4, 3] = -V, V
    B = np.zeros((5, 2))
    B[:4] = B4
    return A, B


def landing_condition(track: StandardTrack) -> dict:
    """The landing condition of ``track``: its steep descent in still air, trimmed at
    :data:`LANDING_ALTITUDE`.

    The airspeed is the track's ground speed and the flight path descends at the steep
    segment's sink rate, sin γ = −steep_sink / ground_speed (on Table 2's track 45 m/s and
    2 m/s). Flying the track exactly would take tan γ = −steep_slope at an airspeed larger by
    1/cos γ; the two differ by 0.1 % of the sink rate and of the speed.

    Returns
    -------
    dict
        ``airspeed`` (m/s), ``gamma`` (rad), ``altitude`` (m): the arguments of
        :func:`~aimc.uav.trim`.
    """
    return {"airspeed": track.ground_speed,
            "gamma": -math.asin(track.steep_sink / track.ground_speed),
            "altitude": LANDING_ALTITUDE}


#: The control periods (s) :func:`design_autopilot` designs for: a kilohertz autopilot to a
#: ten-hertz one.
DT_RANGE = (1e-3, 0.1)
#: The pitch-rate IMC's filter time constant λ_q: at least this many control periods (a
#: filter faster than the samples is no filter) and at most LAM_MAX s (slower than the
#: short period by far).
LAM_PERIODS = 2.0
LAM_MAX = 10.0


def design_autopilot(params=None, dt: float = 0.02,
                     lam_q: float = 0.2, track: StandardTrack | None = None,
                     flare: Flare | None = None) -> AutopilotDesign:
    """Design every loop of :mod:`aimc.autoland.autopilot` from the aircraft's linear models.

    Parameters
    ----------
    params : AircraftParams or flight model, optional
        Default: the shipped parameter file. A flight model (the module docstring), such as
        :class:`aimc.jsbsim.JSBSimModel`, is trimmed and linearised by its own engine.
    dt : float, default 0.02
        Control period (s, in :data:`DT_RANGE`).
    lam_q : float, default 0.2
        Filter time constant of the pitch-rate IMC (s, from :data:`LAM_PERIODS` control
        periods to :data:`LAM_MAX`).
    track : StandardTrack, optional
        The track to be flown (default: Table 2's); the landing condition, and with it the
        outer loops' models and the feed-forward, is its steep descent
        (:func:`landing_condition`).
    flare : Flare, optional
        The flare's settings (default ``Flare()``); the sink-rate loop is placed at its
        ``sink_crossover``.
    """
    model = flight_model(params)
    flare = Flare() if flare is None else flare
    if not isinstance(flare, Flare):
        raise TypeError(f"flare must be a Flare; got {type(flare).__name__}")
    dt = _checks.in_range("dt", dt, *DT_RANGE)
    lam_q = _checks.in_range("lam_q", lam_q, LAM_PERIODS * dt, LAM_MAX)
    if track is not None and not isinstance(track, StandardTrack):
        raise TypeError(f"track must be a StandardTrack; got {type(track).__name__}")
    track = track or StandardTrack()
    nominal = model.trim(**model.nominal)
    landing = model.trim(**landing_condition(track))
    lin_nom = model.linearize(nominal)
    lin_land = model.linearize(landing)
    v = track.ground_speed
    theta_ff = {"level": model.trim(v, 0.0, track.arrival_height).theta,
                "steep": landing.theta,
                "shallow": model.trim(v, -math.atan(track.shallow_slope),
                                      SHALLOW_TRIM_FRACTION * track.shallow_height).theta}
    tau = 1.5 * dt
    D = _delay(tau)
    tau_e = model.elevator_tau
    # the internal model: Gm = −q/δe at the nominal condition (eq. 35), elevator lag as delay
    q_nom = lin_nom.q_over_de()
    gm = DelayedTF(-q_nom, tau_e)
    mismatch = float(abs(lin_land.q_over_de()(1j / lam_q)) / abs(q_nom(1j / lam_q)))
    arx = gm.discretize(dt, fractional="round")  # whole samples: a 4-parameter ARX(2, 2, nk)
    # inner loop as designed, closed on the landing model with the real elevator lag (the loop
    # the outer loops see)
    A, B = _longitudinal(lin_land)
    act = control.tf([1.0], [tau_e, 1.0])
    Gq, Gth, Gh = (-_tf(A, B, i, 0) * act for i in (2, 3, 4))  # per unit IMC output u = −δe
    G_climb = -_output_tf(A, B, A[4], 0) * act  # ḣ = A[4]·x
    Cq = design_imc(gm, lam_q).feedback_controller(pade_order=2) * D
    G_inner = gm.pade(2) * D
    inner_pid = _zn(G_inner, dt)
    P_theta = _closed(Gth, Gq, Cq)
    pitch = _zn(P_theta, dt, OUTER_RULE)
    K_theta = pitch.to_tf()
    P_h = _closed(_closed(Gh, Gq, Cq), P_theta, K_theta)
    height = _zn(P_h, dt, OUTER_RULE)
    P_climb = _closed(_closed(G_climb, Gq, Cq), P_theta, K_theta)  # ḣ per θ_cmd
    P_climb = P_climb * control.tf([1.0], [flare.sink_filter, 1.0])  # the measured sink's filter
    prefilter = (pitch_prefilter(control.feedback(K_theta * P_theta, 1),
                                 above=PREFILTER_SEPARATION * flare.sink_crossover)
                 if flare.pitch_prefilter else None)
    if prefilter is not None:
        P_climb = P_climb * prefilter
    sink = _sink_loop(P_climb, flare.sink_crossover)
    sink_ff = 1.0 / float(abs(P_climb(1j / flare.time_constant)))
    touchdown = flare_touchdown(
        A, B, elevator_tau=tau_e, engine_tau=model.engine_tau, inner=Cq,
        pitch=K_theta, sink=sink, sink_feed_forward=sink_ff, flare=flare, prefilter=prefilter,
        sink0=track.shallow_sink, throttle0=landing.throttle, ground_speed=track.ground_speed)
    # speed with the flight path held: V̇ = X_V V + X_T δT, engine lag and delay by the half
    # rule (the engine lag is the smaller time constant)
    t_engine = model.engine_tau
    t_v = -1.0 / A[0, 0]
    speed = simc_pi(B[0, 1] * t_v, t_v + t_engine / 2, t_engine / 2 + tau, tau_c=SPEED_TAU_C)
    # lateral
    AL, BL = lin_land.lateral  # x = [β, p, r, φ], u = [δa, δr]
    V = landing.airspeed
    l_da, l_p = BL[1, 0], AL[1, 1]
    roll = PIDGains(kp=float(ROLL_WN**2 / l_da),
                    ti=math.inf,
                    td=float(max(0.0, 2 * ROLL_ZETA * ROLL_WN + l_p) / ROLL_WN**2),
                    tau_f=dt)
    course = PIDGains(kp=COURSE_WC * V / G0, ti=4.0 / COURSE_WC)
    cross_track = PIDGains(kp=TRACK_WC / V, ti=math.inf)
    n_dr = BL[2, 1]  # ṙ per rudder
    dutch = next(e for e in np.linalg.eigvals(AL) if e.imag > 1e-9)
    wn, zeta = abs(dutch), -dutch.real / abs(dutch)
    k_r = -2.0 * (0.5 - zeta) * wn / n_dr if zeta < 0.5 else 0.0
    return AutopilotDesign(dt=dt, lam_q=lam_q, nominal=nominal, landing=landing, gm_nominal=gm,
                           arx_nominal=arx, inner_pid=inner_pid, pitch=pitch, height=height,
                           speed=speed, roll=roll, course=course, track=cross_track,
                           yaw_damper=float(k_r),
                           loop_models={"inner": G_inner, "pitch": P_theta, "height": P_h,
                                        "climb": P_climb},
                           flare=flare, sink=sink, sink_feed_forward=sink_ff,
                           flare_touchdown=touchdown, airframe=model.airframe,
                           theta_ff=theta_ff, source=model.name, flare_prefilter=prefilter,
                           model_mismatch=mismatch)

