"""The ``aimc`` command line. ``aimc --help`` lists the subcommands."""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from .experiments.report import markdown_table


def _plain(obj):
    """``obj`` as plain JSON values: numpy arrays and scalars unpacked, tuples as lists and
    every non-finite float (nan, ±inf) as None, so that it prints as ``null``."""
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        obj = obj.tolist()
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    return obj


def _print_json(obj) -> None:
    """Print ``obj`` as standard JSON (RFC 8259: no NaN or Infinity tokens)."""
    print(json.dumps(_plain(obj), allow_nan=False, indent=2))


def cmd_design(args) -> int:
    from .experiments import design_demo
    from .models.process import FOPTD

    cases = None
    if args.foptd:
        K, T, theta = args.foptd
        cases = [design_demo.Case(f"FOPTD K={K:g} T={T:g} θ={theta:g}", FOPTD(K, T, theta))]
    result = design_demo.run(cases)
    if args.out:
        result["figure"] = str(
            design_demo.figure(cases or design_demo.default_cases(), Path(args.out))
        )
    if args.json:
        _print_json(result)
        return 0
    print("Controller parameters and robustness on the true model (delay exact), λ = θ,")
    print("derivative filtered at td/10:\n")
    print(markdown_table(result["rows"]))
    print("\nRobust λ for ±20 % gain and ±30 % delay uncertainty (condition after eq. 12):\n")
    print(markdown_table(result["robust"]))
    if args.out:
        print(f"\nfigure: {result['figure']}")
    return 0


def cmd_rls_demo(args) -> int:
    from .experiments import rls_demo

    result = rls_demo.run(noise_std=args.noise_std, output_noise_std=args.output_noise_std,
                          seed=args.seed, steps=args.steps, period=args.period, f0=args.f0)
    out = Path(args.out)
    result["figures"] = [str(p) for p in rls_demo.figures(result, out)]
    if not args.history:
        result = {k: v for k, v in result.items() if not k.startswith("history")}
    if args.json:
        _print_json(result)
        return 0
    print(f"true θ:        {result['theta_true']}")
    print(f"estimated θ:   {[round(x, 4) for x in result['theta_final']]}")
    print(f"converged at step {result['converged_step']} (paper: about 7)")
    if "theta_final_iv" in result:
        print(f"IV estimate:   {[round(x, 4) for x in result['theta_final_iv']]}")
        print(f"largest relative error: least squares {result['error_rls']:.3%}, "
              f"IV {result['error_iv']:.3%}")
    print("figures: " + ", ".join(result["figures"]))
    return 0


PROCESS_COLUMNS = ["scenario", "controller", "iae", "overshoot", "overshoot_late",
                   "settling_time", "model_following_iae", "stable", "control_effort"]


def _processes(out: Path, seed: int = 0) -> tuple[list[dict], list[Path]]:
    from .experiments import process_scenarios

    rows, runs = process_scenarios.run(seed=seed)
    figures = [process_scenarios.figure(sc, series, out) for sc, series in runs.values()]
    return rows, figures


def cmd_processes(args) -> int:
    rows, figures = _processes(Path(args.out), args.seed)
    if args.json:
        _print_json(rows)
        return 0
    print(markdown_table(rows, PROCESS_COLUMNS, digits=3))
    print("\nfigures: " + ", ".join(str(f) for f in figures))
    return 0


def cmd_aircraft(args) -> int:
    from .experiments import aircraft_report

    r = aircraft_report.report(args.params)
    if args.json:
        _print_json(r)
        return 0
    print(aircraft_report.text(r))
    return 0


def _wind(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise ValueError(f"--wind must be N,E,D (three numbers in m/s); got {text!r}")
    return tuple(float(p) for p in parts)


def cmd_landing(args) -> int:
    from .autoland import fly

    res = fly(args.controller, _wind(args.wind), args.turbulence, seed=args.seed)
    m = res.metrics[0]
    out = {"controller": args.controller, "wind": list(res.wind), "turbulence": args.turbulence,
           "seed": args.seed, **m}
    if args.out:
        out["figure"] = str(_landing_figure(res, Path(args.out)))
    if args.json:
        _print_json(out)
        return 0
    if not m["touched_down"]:
        print("no touchdown within the run")
        return 1
    print(f"touchdown at t = {m['time']:.2f} s: x = {m['x']:.2f} m, y = {m['y']:.2f} m from the "
          f"aim point, sink {m['sink_rate']:.2f} m/s, airspeed {m['airspeed']:.1f} m/s, ground "
          f"speed {m['ground_speed']:.1f} m/s, pitch {m['pitch_deg']:.2f}°, bank "
          f"{m['bank_deg']:.2f}°; bounced: {m['bounced']}; roll-out {m['rollout_distance']:.0f} m")
    if "figure" in out:
        print(f"wrote {out['figure']}")
    return 0


def _landing_figure(res, out: Path) -> Path:
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    s = res.series
    for ax, (key, label) in zip(axes, (("height", "wheel height (m)"),
                                        ("airspeed", "airspeed (m/s)"),
                                        ("sink_rate", "sink rate (m/s)"), ("pitch", "pitch (°)")),
                                strict=True):
        ax.plot(res.t, s[key][:, 0], lw=1.0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    axes[0].set_title(f"{res.controller.upper()} landing, wind {res.wind}", fontsize=9)
    fig.tight_layout()
    path = out / f"landing_{res.controller}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


@dataclass(frozen=True)
class _Section:
    """What one study of ``aimc reproduce`` hands back: its Markdown section (written to
    ``NAME.md`` and printed), the table for ``NAME.csv`` if it has one, and the other things
    it wrote (paths, or phrases such as "7 figures in out/processes") for the "wrote" line."""

    markdown: str
    outputs: list
    csv_rows: list[dict] | None = None


def _study_design(out: Path, args) -> _Section:
    from .experiments import design_demo

    result = design_demo.run()
    figure = design_demo.figure(design_demo.default_cases(), out)
    return _Section("## IMC and tuning-rule designs (paper §2–2.2)\n\n"
                    + markdown_table(result["rows"])
                    + "\n\n### Robust λ (±20 % gain, ±30 % delay)\n\n"
                    + markdown_table(result["robust"]), [figure])


def _study_rls(out: Path, args) -> _Section:
    from .experiments import rls_demo

    fig4 = rls_demo.run()
    rls_demo.figures(fig4, out)
    bias = rls_demo.run(output_noise_std=0.5, steps=2000)
    rls_demo.figures(bias, out / "rls_bias")
    noisy = "output noise σ = 0.5, 2000 steps"
    rows = [
        {"experiment": "Figure 4 (σ_u = 0.1, 50 steps)", "estimator": "least squares",
         "theta_final": _round(fig4["theta_final"]), "converged_step": fig4["converged_step"],
         "max_rel_error": fig4["error_rls"]},
        {"experiment": noisy, "estimator": "least squares",
         "theta_final": _round(bias["theta_final"]), "converged_step": bias["converged_step"],
         "max_rel_error": bias["error_rls"]},
        {"experiment": noisy, "estimator": "instrumental variables",
         "theta_final": _round(bias["theta_final_iv"]),
         "converged_step": bias["converged_step_iv"], "max_rel_error": bias["error_iv"]},
    ]
    return _Section("## Parameter adaptation (paper §3.1, Figure 4; true θ = [1.5, 0.6, 2, -1.4], "
                    "paper: converged in about 7 steps)\n\n" + markdown_table(rows),
                    [out / "fig4_rls.png", out / "rls_bias"])


def _study_processes(out: Path, args) -> _Section:
    rows, figures = _processes(out / "processes")
    return _Section("## Process scenarios: AIMC against fixed IMC and PID\n\n"
                    + markdown_table(rows, PROCESS_COLUMNS, digits=3),
                    [f"{len(figures)} figures in {out / 'processes'}"])


def _study_table3(out: Path, args) -> _Section:
    from .experiments import table3

    rows, results = table3.run()
    paths = table3.figures(results, out / "landing")
    return _Section("## Table 3: touchdown of the UAV under three winds (ours beside the "
                    "paper's)\n\n" + table3.markdown(rows),
                    [f"{len(paths)} figures (6–17 and the pitch-rate loop) in {out / 'landing'}"],
                    csv_rows=rows)


def _study_monte_carlo(out: Path, args) -> _Section:
    from .experiments import table3

    n = args.landings
    rows, points = table3.monte_carlo(n=n, turbulence="light")
    figure = table3.scatter_figure(points, out / "landing" / "touchdown_scatter.png")
    return _Section(f"## Table 3 in light turbulence: {n} landings per cell, the same seeds for "
                    "every controller (AIMC also without its MRAC compensation)\n\n"
                    + markdown_table(rows, digits=3), [figure], csv_rows=rows)


def _study_elevator(out: Path, args) -> _Section:
    from .experiments import elevator_mismatch

    rows = elevator_mismatch.run()
    figure = elevator_mismatch.figure(rows, out / "landing" / "elevator_mismatch.png")
    series = elevator_mismatch.time_series_figure(out / "landing" / "elevator_0.6.png")
    return _Section("## Landing with an elevator stronger or weaker than designed (calm air, "
                    "one seed)\n\n" + markdown_table(rows, digits=3), [figure, series],
                    csv_rows=rows)


#: ``aimc reproduce``: (NAME, study) in the order they run; each study computes, writes its
#: figures under the output folder and returns a :class:`_Section`.
STUDIES = (
    ("design", _study_design),
    ("rls", _study_rls),
    ("processes", _study_processes),
    ("table3", _study_table3),
    ("table3_monte_carlo", _study_monte_carlo),
    ("elevator_mismatch", _study_elevator),
)


def _write_section(out: Path, name: str, section: _Section) -> list:
    """``NAME.csv`` (if any) and ``NAME.md``; returns every path written, for the summary."""
    written = []
    if section.csv_rows is not None:
        from .experiments.table3 import write_csv

        written.append(write_csv(section.csv_rows, out / f"{name}.csv"))
    md = out / f"{name}.md"
    md.write_text(section.markdown + "\n")
    return [*written, md, *section.outputs]


def cmd_reproduce(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for i, (name, study) in enumerate(STUDIES):
        section = study(out, args)
        written = _write_section(out, name, section)
        if i:
            print()
        print(section.markdown + "\n")
        print(f"wrote {_and(written)}")
    return 0


def _and(items) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    items = [str(x) for x in items]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _round(values, digits: int = 4) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="aimc",
        description="Adaptive internal model control: design, adaptation and the paper's studies.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    d = sub.add_parser("design", help="IMC, IMC-PID and baseline tuning rules with their margins")
    d.add_argument("--foptd", nargs=3, type=float, metavar=("K", "T", "THETA"),
                   help="design for this FOPTD process instead of the five demonstration ones")
    d.add_argument("--out", help="directory for the |S(jω)| figure")
    d.add_argument("--json", action="store_true", help="print one JSON object")
    d.set_defaults(func=cmd_design)

    q = sub.add_parser("rls-demo", help="the paper's §3.1 experiment (Figure 4): RLS on an ARX "
                       "process; with output noise, least squares beside instrumental variables")
    q.add_argument("--noise-std", type=float, default=0.1,
                   help="std of the white noise added to the square-wave input (default 0.1)")
    q.add_argument("--output-noise-std", type=float, default=0.0,
                   help="std of white measurement noise on the output (default 0)")
    q.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    q.add_argument("--steps", type=int, default=50, help="number of updates (default 50)")
    q.add_argument("--period", type=int, default=10,
                   help="square-wave period in samples (default 10)")
    q.add_argument("--f0", type=float, default=1000.0, help="initial covariance F0 = f0·I")
    q.add_argument("--out", default="out", help="directory for the figures (default out)")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.add_argument("--history", action="store_true", help="include the estimates of every step")
    q.set_defaults(func=cmd_rls_demo)

    pr = sub.add_parser("processes", help="process-control scenarios: ZN-PID, SIMC PI, IMC-PID, "
                        "IMC, AIMC and AIMC+MRAC on drift, jumps, delay mismatch, load and noise, "
                        "and a right-half-plane zero")
    pr.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    pr.add_argument("--out", default="out", help="directory for the figures (default out)")
    pr.add_argument("--json", action="store_true", help="print a JSON list of rows")
    pr.set_defaults(func=cmd_processes)

    ac = sub.add_parser("aircraft", help="the UAV model: trim at landing and cruise, linear "
                        "models (eq. 34), modes, stall speed, q/δe")
    ac.add_argument("--params", help="aircraft parameter file (TOML; default: the paper's UAV)")
    ac.add_argument("--json", action="store_true", help="print one JSON object")
    ac.set_defaults(func=cmd_aircraft)

    la = sub.add_parser("landing", help="one autonomous landing of the UAV on the standard track")
    la.add_argument("--controller", choices=("imc", "aimc", "pid"), default="aimc",
                    help="pitch-rate loop (default aimc)")
    la.add_argument("--wind", default="0,0,0", help="NED wind in m/s, e.g. 6,10,0 (default calm)")
    la.add_argument("--turbulence", choices=("none", "light", "moderate", "severe"),
                    default="none", help="Dryden turbulence (default none)")
    la.add_argument("--seed", type=int, default=0, help="turbulence and sensor-noise seed")
    la.add_argument("--out", help="directory for a figure of the landing")
    la.add_argument("--json", action="store_true", help="print the touchdown metrics as JSON")
    la.set_defaults(func=cmd_landing)

    r = sub.add_parser("reproduce", help="the main job: every study, tables and figures in --out")
    r.add_argument("--out", default="out", help="output directory (default: out)")
    r.add_argument("--landings", type=int, default=200,
                   help="landings per cell of the turbulence Monte Carlo (default 200)")
    r.set_defaults(func=cmd_reproduce)
    return p


def _join_negative_vectors(argv: list[str]) -> list[str]:
    """``--wind -6,-10,0`` → ``--wind=-6,-10,0``: argparse would take the value for an option."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] == "--wind" and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append(f"--wind={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_join_negative_vectors(sys.argv[1:] if argv is None else argv))
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError) as exc:
        print(f"aimc {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
