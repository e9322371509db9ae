"""``slipguard control SCENARIO (--mu X | --explore SCENARIO...) [--controller C] [--engine E] -o run.csv``.

Simulate a closed-loop scenario with a grip controller (docs/control.md):
``kf`` (the residual law) or a baseline (``constant``, ``increase-only``,
``cone``).  mu_hat is given, or estimated by exploring the given exploration
scenarios first.  Writes the run (format v1 plus ``fn_cmd, residual, alarm,
mu_hat``) and prints its control scores.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from slipguard.control.registry import CONTROLLER_NAMES
from slipguard.engines import ENGINES

#: plain-text description of ``slipguard control --help``
DESCRIPTION = """\
Simulate a closed-loop scenario with a grip controller in the loop
(docs/control.md): kf (the residual law) or a baseline (constant,
increase-only, cone).  mu_hat is given with --mu, or estimated by exploring
the given exploration scenarios first (as slipguard explore does).  Writes
the run (the columns of slipguard simulate plus fn_cmd, residual, alarm,
mu_hat) and prints its control scores: gross slip and creep (mm), mean and
peak grip force (N), efficiency (mean grip over the least grip that holds)
and whether the object was held or lost."""

EPILOG = """\
example:
  slipguard control lift-and-shake --mu 0.588 -o cl.csv --plot cl.png
  slipguard control lift-and-shake -o cl.csv --explore explore-fn1.5 explore-fn3 explore-fn4.5
  slipguard control payload-bump --mu 0.6 --dither --engine mujoco -o cl.csv"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "control",
        help="simulate a scenario with a grip controller in the loop",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "scenario",
        help="a closed-loop scenario file or built-in name (with [actuator]; without one, an ideal "
        "actuator of 0-20 N is assumed)",
    )
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument(
        "--mu",
        type=float,
        metavar="X",
        help="friction estimate mu_hat, dimensionless, > 0 (this or --explore is required)",
    )
    g.add_argument(
        "--explore",
        nargs="+",
        metavar="SCENARIO",
        help="exploration scenarios that give mu_hat (this or --mu is required); it takes every "
        "name after it, so put it last",
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLER_NAMES,
        default="kf",
        help="grip controller: kf (the residual law, default) or a baseline",
    )
    p.add_argument(
        "--dither",
        action="store_true",
        help="add a small periodic grip component (docs/dither.md); its amplitude and frequency are "
        "chosen from the actuator and the contact unless given below (default: no dither)",
    )
    p.add_argument(
        "--dither-amplitude",
        type=float,
        metavar="N",
        help="the dither's amplitude in fn at the contact, N (implies --dither; default 0.06, lowered "
        "to half the actuator's rate limit)",
    )
    p.add_argument(
        "--dither-frequency",
        type=float,
        metavar="HZ",
        help="the dither's frequency, Hz (implies --dither; default: from the actuator's band and the "
        "contact's resonances)",
    )
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="lugre",
        help="simulate on slipguard's LuGre model (default) or on MuJoCo's contact (slipguard[mujoco]), whose "
        "pressing motor is what the controller commands; --explore's scenarios run on the same engine",
    )
    p.add_argument("-o", "--output", required=True, metavar="TABLE", help="required: output table, .csv or .parquet")
    p.add_argument(
        "--plot", metavar="PNG", help="also draw the run: forces, grip command, utilisation, slip (default: no figure)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.io.tables import check_outputs

    check_outputs(("-o", args.output), ("--plot", args.plot))
    from slipguard.evaluation.control_scores import closed_loop_run, control_score, friction_estimate
    from slipguard.scenario import load_scenario

    if args.engine == "mujoco":
        from slipguard.sim.mujoco import require_mujoco

        require_mujoco()  # (before any run: the error names the package and its install command)
    scenario = load_scenario(args.scenario)
    mu = friction_estimate(args.mu, args.explore, args.engine)
    from slipguard.estimation.exploration import mu_warning

    if warning := mu_warning(mu, "--mu" if args.mu is not None else "the exploration's mu_hat"):
        print(f"slipguard control: warning: {warning}", file=sys.stderr)
    extra, said = {}, ""
    if args.dither or args.dither_amplitude is not None or args.dither_frequency is not None:
        dither = _dither(args, scenario)
        extra["dither"] = dither
        said = f", dither {dither.amplitude:.3g} N at {dither.frequency:.3g} Hz"
    run_ = closed_loop_run(scenario, args.controller, mu, engine=args.engine, **extra)
    out = str(args.output)
    if out.endswith(".parquet"):
        run_.to_parquet(out)
    else:
        run_.to_csv(out)
    if args.plot:
        run_.plot(args.plot)
    s = control_score(run_, args.controller)
    note = "" if scenario.actuator is not None else " (no [actuator]: ideal actuator, 0-20 N)"
    if args.engine != "lugre":
        note += f" on {args.engine}"
    print(
        f"{scenario.label}: controller {args.controller}, mu_hat {mu:.4f}{note}{said}: "
        f"gross slip {s['slip_mm']:.3f} mm, creep {s['creep_mm']:.3f} mm, fn mean {s['fn_mean']:.3f} N, "
        f"peak {s['fn_peak']:.3f} N, "
        f"efficiency {s['efficiency']:.2f}, {'LOST' if s['lost'] else 'held'} -> {out}"
    )
    return 0


def _dither(args: argparse.Namespace, scenario: Any) -> Any:
    """The dither the options ask for (the defaults of :func:`slipguard.control.dither.default_dither`)."""
    from slipguard.control.dither import DEFAULT_AMPLITUDE, Dither, default_dither
    from slipguard.errors import EstimationError

    if args.controller != "kf":
        msg = f"--dither is an option of the kf controller, not of {args.controller}"
        raise EstimationError(msg)
    for flag, v in (("--dither-amplitude", args.dither_amplitude), ("--dither-frequency", args.dither_frequency)):
        if v is not None and not v > 0:
            msg = f"{flag} must be > 0, got {v}"
            raise EstimationError(msg)
    if args.dither_frequency is None:
        return default_dither(scenario.contact, scenario.actuator, scenario.sensor.rate, args.dither_amplitude)
    amplitude = DEFAULT_AMPLITUDE if args.dither_amplitude is None else args.dither_amplitude
    return Dither(amplitude, args.dither_frequency)
