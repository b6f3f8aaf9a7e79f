"""PID tuning rules: IMC-PID (paper eqs. 13–16) and the baselines it is compared against.

Every rule returns a :class:`PIDGains` in the ideal (ISA) form

    u = kp · ( e + (1/ti) ∫ e dt + td · de/dt )

optionally with a first-order filter of time constant ``tau_f`` on the derivative term and a
first-order ``lag`` in series with the whole controller.

Rules
-----
``imc_pid``      Rivera, Morari & Skogestad (1986), the paper's eq. 16 (and the all-pass variant).
``imc_pi``       IMC-PI with the first-order Taylor delay ``e^{-θs} ≈ 1 − θs``.
``simc_pi``      Skogestad (2003), FOPTD.
``simc_pid``     Skogestad (2003), SOPTD (series form converted to ISA).
``amigo_pi``     Åström & Hägglund (2004; *Advanced PID Control* 2006, eqs. 7.5–7.6).
``amigo_pid``    as above.
``ziegler_nichols``  the closed-loop (ultimate-sensitivity) rule of 1942, with Ku and Pu from
                 the model's exact phase crossover.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import control
import numpy as np

from .. import _checks
from ..models.process import as_model
from .frequency import ultimate_point


@dataclass(frozen=True)
class PIDGains:
    """PID parameters in the ideal ISA form.

    Attributes
    ----------
    kp : float
        Proportional gain (sign follows the process gain).
    ti : float
        Integral time (s); ``math.inf`` for no integral action.
    td : float, default 0.0
        Derivative time (s).
    tau_f : float, default 0.0
        Time constant of the first-order derivative filter ``td s/(tau_f s + 1)`` (s); 0 for an
        ideal derivative.
    lag : float, default 0.0
        Time constant of a first-order filter in series with the whole controller (s).
    """

    kp: float
    ti: float
    td: float = 0.0
    tau_f: float = 0.0
    lag: float = 0.0

    def __post_init__(self):
        _checks.real("kp", self.kp)
        ti = self.ti
        if isinstance(ti, bool) or not isinstance(ti, numbers.Real | np.floating | np.integer):
            raise TypeError(f"ti must be a real number (math.inf for no integral action); got "
                            f"{ti!r} ({type(ti).__name__})")
        if not (ti > 0.0):
            raise ValueError(f"ti must be > 0 (math.inf for no integral action); got {ti}")
        _checks.nonnegative("td", self.td)
        _checks.nonnegative("tau_f", self.tau_f)
        _checks.nonnegative("lag", self.lag)

    @property
    def ki(self) -> float:
        """Integral gain of the parallel form, ``kp/ti``."""
        return self.kp / self.ti

    @property
    def kd(self) -> float:
        """Derivative gain of the parallel form, ``kp·td``."""
        return self.kp * self.td

    def parallel(self) -> tuple[float, float, float]:
        """Gains of the parallel form ``kp e + ki ∫e + kd de/dt``: ``(kp, ki, kd)``."""
        return self.kp, self.ki, self.kd

    def with_derivative_filter(self, N: float = 10.0) -> PIDGains:
        """The same gains with the derivative filtered at ``tau_f = td/N``."""
        N = _checks.positive("N", N)
        return PIDGains(self.kp, self.ti, self.td, self.td / N, self.lag)

    def to_tf(self) -> control.TransferFunction:
        """The controller as a python-control transfer function.

        ``kp (1 + 1/(ti s) + td s/(tau_f s + 1)) / (lag s + 1)``. With ``td > 0`` and
        ``tau_f = lag = 0`` the result is improper (an ideal derivative).
        """
        s = control.tf("s")
        c = control.tf([self.kp], [1.0])
        if math.isfinite(self.ti):
            c = c + self.kp / (self.ti * s)
        if self.td > 0.0:
            c = c + self.kp * self.td * s / (self.tau_f * s + 1)
        if self.lag > 0.0:
            c = c / (self.lag * s + 1)
        return c

    def response(self, omega) -> np.ndarray:
        """Exact complex frequency response ``C(jω)``."""
        s = 1j * _checks.finite_array("omega", omega)
        with np.errstate(divide="ignore"):
            integral = 1.0 / (self.ti * s) if math.isfinite(self.ti) else 0.0
        c = self.kp * (1.0 + integral + self.td * s / (self.tau_f * s + 1.0))
        return c / (self.lag * s + 1.0)


@dataclass(frozen=True, kw_only=True)
class ZieglerNicholsGains(PIDGains):
    """Ziegler–Nichols gains plus the ultimate point they came from.

    Attributes
    ----------
    ku : float
        Ultimate gain (sign of the process gain).
    pu : float
        Ultimate period (s).
    """

    ku: float
    pu: float


def _foptd(K, T, theta):
    K = _checks.real("K", K)
    if K == 0.0:
        raise ValueError("K must be non-zero")
    return K, _checks.positive("T", T), _checks.nonnegative("theta", theta)


def _gains(rule: str, args: dict, **gains) -> PIDGains:
    """PIDGains from a rule's results, or a ValueError naming the rule's arguments when a gain
    is beyond the float range (or kp or ti underflows to zero)."""
    with np.errstate(all="ignore"):
        values = {k: float(v) for k, v in gains.items()}
    bad = {k: v for k, v in values.items()
           if not math.isfinite(v) or (k in ("kp", "ti") and v == 0.0)}
    if bad:
        given = ", ".join(f"{k}={v:g}" for k, v in args.items())
        got = ", ".join(f"{k} = {v:g}" for k, v in bad.items())
        raise ValueError(f"{rule} with {given} gives {got}: the arguments are too far apart for "
                         "the float range; rescale the model (units of time, gain)")
    return PIDGains(**values)


def imc_pid(K: float, T: float, theta: float, lam: float, variant: str = "paper") -> PIDGains:
    """IMC-PID for ``K e^{-θs}/(Ts + 1)`` with a first-order Padé delay (paper eqs. 13–16).

    ``variant="paper"`` (eq. 16; Rivera, Morari & Skogestad 1986, ``G+ = 1 − θs/2``)::

        kp = (2T + θ) / (K (2λ + θ)),  ti = T + θ/2,  td = Tθ / (2T + θ)

    ``variant="allpass"`` (``G+ = (1 − θs/2)/(1 + θs/2)``) gives the same ti and td with
    ``kp = (2T + θ)/(2K(λ + θ))`` and a series lag ``λθ/(2(λ + θ))``.

    Parameters
    ----------
    K : float
        Process gain (non-zero).
    T : float
        Time constant (s, > 0).
    theta : float
        Dead time (s, >= 0).
    lam : float
        Filter time constant λ (s, > 0).
    variant : {"paper", "allpass"}

    Examples
    --------
    >>> g = imc_pid(K=1.0, T=10.0, theta=2.0, lam=2.0)
    >>> round(g.kp, 4), g.ti, round(g.td, 4)
    (3.6667, 11.0, 0.9091)
    """
    K, T, theta = _foptd(K, T, theta)
    lam = _checks.filter_lambda(lam, theta)
    _checks.choice("variant", variant, ("paper", "allpass"))
    args = {"K": K, "T": T, "theta": theta, "lam": lam}
    with np.errstate(all="ignore"):
        T, theta, K, lam = (np.float64(v) for v in (T, theta, K, lam))
        ti = T + theta / 2.0
        td = T * theta / (2.0 * T + theta)
        if variant == "paper":
            return _gains("imc_pid", args, kp=(2.0 * T + theta) / (K * (2.0 * lam + theta)),
                          ti=ti, td=td)
        return _gains("imc_pid", args, kp=(2.0 * T + theta) / (2.0 * K * (lam + theta)), ti=ti,
                      td=td, lag=lam * theta / (2.0 * (lam + theta)))


def imc_pi(K: float, T: float, theta: float, lam: float) -> PIDGains:
    """IMC-PI for FOPTD with ``e^{-θs} ≈ 1 − θs``: ``kp = T/(K(λ + θ))``, ``ti = T``.

    (Rivera, Morari & Skogestad 1986, Table 1.)
    """
    K, T, theta = _foptd(K, T, theta)
    lam = _checks.filter_lambda(lam, theta)
    with np.errstate(all="ignore"):
        kp = np.float64(T) / (np.float64(K) * (np.float64(lam) + theta))
    return _gains("imc_pi", {"K": K, "T": T, "theta": theta, "lam": lam}, kp=kp, ti=T)


def _simc_tau_c(tau_c, theta: float) -> float:
    """SIMC's closed-loop time constant: ``tau_c``, or the "tight" τc = θ; τc + θ must be > 0."""
    tau_c = theta if tau_c is None else _checks.nonnegative("tau_c", tau_c)
    if tau_c + theta <= 0.0:
        raise ValueError("tau_c + theta must be > 0; got tau_c = theta = 0: the process has no "
                         "dead time, so the default 'tight' tau_c = theta is 0 too; give "
                         "tau_c > 0")
    return tau_c


def simc_pi(K: float, T: float, theta: float, tau_c: float | None = None) -> PIDGains:
    """SIMC PI for FOPTD (Skogestad 2003): ``kp = T/(K(τc + θ))``, ``ti = min(T, 4(τc + θ))``.

    ``tau_c`` defaults to the "tight" choice ``τc = θ`` (then needs θ > 0).
    """
    K, T, theta = _foptd(K, T, theta)
    tau_c = _simc_tau_c(tau_c, theta)
    with np.errstate(all="ignore"):
        kp = np.float64(T) / (np.float64(K) * (np.float64(tau_c) + theta))
        ti = min(np.float64(T), 4.0 * (np.float64(tau_c) + theta))
    return _gains("simc_pi", {"K": K, "T": T, "theta": theta, "tau_c": tau_c}, kp=kp, ti=ti)


def simc_pid(
    K: float, T1: float, T2: float, theta: float, tau_c: float | None = None
) -> PIDGains:
    """SIMC PID for SOPTD ``K e^{-θs}/((T1 s + 1)(T2 s + 1))``, T1 >= T2 (Skogestad 2003).

    Series form ``kc (1 + 1/(τI s))(1 + τD s)`` with ``kc = T1/(K(τc + θ))``,
    ``τI = min(T1, 4(τc + θ))``, ``τD = T2``, converted to ISA:
    ``kp = kc (1 + τD/τI)``, ``ti = τI + τD``, ``td = τI τD/(τI + τD)``.
    """
    K = _checks.real("K", K)
    if K == 0.0:
        raise ValueError("K must be non-zero")
    T1 = _checks.positive("T1", T1)
    T2 = _checks.positive("T2", T2)
    T1, T2 = max(T1, T2), min(T1, T2)
    theta = _checks.nonnegative("theta", theta)
    tau_c = _simc_tau_c(tau_c, theta)
    with np.errstate(all="ignore"):
        T1, T2, K, tau_c = (np.float64(v) for v in (T1, T2, K, tau_c))
        kc = T1 / (K * (tau_c + theta))
        tau_i = min(T1, 4.0 * (tau_c + theta))
        tau_d = T2
        return _gains("simc_pid", {"K": K, "T1": T1, "T2": T2, "theta": theta, "tau_c": tau_c},
                      kp=kc * (1.0 + tau_d / tau_i), ti=tau_i + tau_d,
                      td=tau_i * tau_d / (tau_i + tau_d))


def _amigo_args(K, T, theta):
    K, T, theta = _foptd(K, T, theta)
    if theta <= 0.0:
        raise ValueError(f"theta must be > 0 for the AMIGO rules (they scale with the dead time "
                         f"L = theta); got theta = {theta}")
    return K, T, theta


def amigo_pi(K: float, T: float, theta: float) -> PIDGains:
    """AMIGO PI for FOPTD (Åström & Hägglund 2004)::

        kp = 0.15/K + (0.35 − LT/(L + T)²) T/(K L),  ti = 0.35 L + 13 L T²/(T² + 12 L T + 7 L²)
    """
    K, T, L = _amigo_args(K, T, theta)
    with np.errstate(all="ignore"):
        K, T, L = (np.float64(v) for v in (K, T, L))
        kp = 0.15 / K + (0.35 - L * T / (L + T) ** 2) * T / (K * L)
        ti = 0.35 * L + 13.0 * L * T**2 / (T**2 + 12.0 * L * T + 7.0 * L**2)
    return _gains("amigo_pi", {"K": K, "T": T, "theta": L}, kp=kp, ti=ti)


def amigo_pid(K: float, T: float, theta: float) -> PIDGains:
    """AMIGO PID for FOPTD (Åström & Hägglund 2004)::

        kp = (0.2 + 0.45 T/L)/K,  ti = (0.4 L + 0.8 T) L/(L + 0.1 T),  td = 0.5 L T/(0.3 L + T)

    The authors recommend it for relative dead time L/(L + T) above about 0.3; it is returned
    for any L > 0.
    """
    K, T, L = _amigo_args(K, T, theta)
    with np.errstate(all="ignore"):
        K, T, L = (np.float64(v) for v in (K, T, L))
        return _gains("amigo_pid", {"K": K, "T": T, "theta": L}, kp=(0.2 + 0.45 * T / L) / K,
                      ti=(0.4 * L + 0.8 * T) * L / (L + 0.1 * T),
                      td=0.5 * L * T / (0.3 * L + T))


#: Ziegler–Nichols closed-loop rule: (kp/Ku, ti/Pu, td/Pu). Besides the 1942 rows (p, pi, pid),
#: the later rows of the same ultimate-sensitivity method: Pessen's integral rule and the
#: "some overshoot" and "no overshoot" PID settings (as tabulated e.g. by Seborg, Edgar &
#: Mellichamp, *Process Dynamics and Control*).
ZIEGLER_NICHOLS = {
    "p": (0.5, math.inf, 0.0),
    "pi": (0.45, 1 / 1.2, 0.0),
    "pd": (0.8, math.inf, 0.125),
    "pid": (0.6, 0.5, 0.125),
    "pessen": (0.7, 0.4, 0.15),
    "pid-some-overshoot": (1 / 3, 0.5, 1 / 3),
    "pid-no-overshoot": (0.2, 0.5, 1 / 3),
}


def ziegler_nichols(G, delay: float = 0.0, kind: str = "pid") -> ZieglerNicholsGains:
    """Ziegler–Nichols closed-loop (ultimate-sensitivity) tuning from a model.

    The ultimate gain Ku and period Pu come from the model's exact phase crossover
    (:func:`aimc.design.frequency.ultimate_point`; the delay is not approximated). Then

    ========================  ==========  ===========  ==========
    kind                      kp          ti           td
    ========================  ==========  ===========  ==========
    ``p``                     0.5 Ku      ∞            0
    ``pi``                    0.45 Ku     Pu / 1.2     0
    ``pd``                    0.8 Ku      ∞            Pu / 8
    ``pid``                   0.6 Ku      Pu / 2       Pu / 8
    ``pessen``                0.7 Ku      0.4 Pu       0.15 Pu
    ``pid-some-overshoot``    Ku / 3      Pu / 2       Pu / 3
    ``pid-no-overshoot``      0.2 Ku      Pu / 2       Pu / 3
    ========================  ==========  ===========  ==========

    Parameters
    ----------
    G : control.TransferFunction or DelayedTF
        The process (rational part plus ``delay``, or a model carrying its delay).
    delay : float, default 0.0
        Dead time (s) of a bare transfer function.
    kind : {"pid", "pi", "p", "pd", "pessen", "pid-some-overshoot", "pid-no-overshoot"}
    """
    _checks.choice("kind", kind, tuple(ZIEGLER_NICHOLS))
    up = ultimate_point(as_model(G, delay))
    a, b, c = ZIEGLER_NICHOLS[kind]
    return ZieglerNicholsGains(
        kp=a * up.gain, ti=b * up.period, td=c * up.period, ku=up.gain, pu=up.period
    )
