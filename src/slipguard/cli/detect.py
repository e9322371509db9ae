"""``slipguard detect LOG --contact SCENARIO [--method M] [--mu X] -o out.csv [--plot out.png]``.

Run a slip detector over a recorded log (columns ``t, ft, fn`` and optionally
``base``; other columns are ignored) with the contact parameters of a scenario
file's ``[contact]``; write ``t, residual, statistic, alarm, sliding,
slip_velocity, slip_displacement``.  The report
names the sensor faults met (lost samples, outliers, gaps in the data and
where the filters started again; docs/detection.md, "Sensor faults").

A long CSV or Parquet log (more than about 4 million rows, or any length with
``--chunk-rows N``) is read in chunks of N rows: it is checked whole first,
then streamed through the detector, whose state carries from chunk to chunk
(the output is the same as reading it at once), and the table is written as
it goes, to a temporary file renamed into place at the end.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from slipguard.cli.log_args import add_log_arguments, log_from_args
from slipguard.errors import EstimationError
from slipguard.estimation.methods import METHODS
from slipguard.io.logs import EPOCH_MIN, shift_note
from slipguard.io.tables import check_outputs, write_table
from slipguard.scenario import load_scenario

#: logs of more rows than this are read in chunks unless --chunk-rows says otherwise
AUTO_CHUNK_ROWS = 4_000_000

#: plain-text description of ``slipguard detect --help``
DESCRIPTION = f"""\
Run a slip detector over a recorded force log (columns t in s, ft and fn in
N, and optionally base in m; other columns are ignored) with the contact
parameters of a scenario's [contact], and write the table t, residual,
statistic, alarm (0/1: the onset alarm), sliding (0/1: sliding now, until the
contact sticks again), slip_velocity (m/s, pad minus object) and
slip_displacement (m, since the first sample).  Prints the number of alarms and the first one, how
the sample times were taken, and the sensor faults met (lost samples,
outliers, gaps in the data and where the filters started again; see
docs/detection.md, "Sensor faults").

Give --mu (a friction estimate, from "slipguard explore"): without it the
detector works on the force alone, with no friction-cone term, and finds
only abrupt slips (a break-away with a Stribeck drop, a friction drop, a
jolt), not a load that slowly reaches the friction limit (docs/detection.md,
section 7: 8 of 21 events on the built-in suite instead of 21).

A long CSV or Parquet log (more than about {AUTO_CHUNK_ROWS} rows, or any length with
--chunk-rows N) is read in chunks of N rows: checked whole first, then
streamed through the detector, whose state carries from chunk to chunk (the
output is the same as reading it at once); the table is written as it goes,
to a temporary file renamed into place at the end."""

EPILOG = """\
example:
  slipguard simulate ramp-to-slip -o run.csv
  slipguard detect run.csv --contact ramp-to-slip --mu 0.588 -o alarms.csv --plot alarms.png"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "detect",
        help="detect slip in a recorded force log",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("log", help="the log: CSV, Parquet or ROS 2 bag (folder or .mcap/.db3)")
    p.add_argument(
        "--contact",
        required=True,
        metavar="SCENARIO",
        help="required: scenario file or built-in name whose [contact] (the sensor's pad and the object) "
        "the detector models",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default="kf",
        help="detector: kf (the model-based Kalman detector, default), a baseline: cone "
        "(|ft| >= 0.95 mu_hat fn), highpass, innovation; or dither (a lock-in of ft against a "
        "periodic grip: sliding and mu_hat with no --mu, docs/dither.md)",
    )
    p.add_argument(
        "--mu",
        type=float,
        metavar="X",
        help="friction estimate mu_hat, dimensionless, > 0 (from slipguard explore); left out: force "
        "only, no friction-cone term, fewer slips found (the cone method then uses the file's "
        "mu_d, an oracle)",
    )
    p.add_argument(
        "--dither-frequency",
        type=float,
        metavar="HZ",
        help="method dither: the grip dither's frequency, Hz (default: found in fn; docs/dither.md)",
    )
    p.add_argument(
        "--noise", type=float, metavar="N", help="noise standard deviation of ft, N (default: estimated from the log)"
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="TABLE",
        help="required: output table, .csv or .parquet (t, residual, statistic, alarm, sliding, "
        "slip_velocity, slip_displacement)",
    )
    p.add_argument(
        "--plot",
        metavar="PNG",
        help="also draw forces, residual, statistic and alarms (default: no figure; reads the log whole)",
    )
    p.add_argument(
        "--timing",
        choices=("auto", "grid", "stamps"),
        default="auto",
        help="time stamps that jitter: auto uses the regular grid they jitter around when they fit "
        "one (stamping noise), else the stamps; grid requires it; stamps takes them as they "
        "are (default auto)",
    )
    p.add_argument(
        "--chunk-rows",
        type=int,
        metavar="N",
        help="read the log N rows at a time (default: in chunks of 250000 above about "
        f"{AUTO_CHUNK_ROWS} rows; 0: always whole)",
    )
    add_log_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    check_outputs(("-o", args.output), ("--plot", args.plot))
    if args.mu is not None and not args.mu > 0:
        msg = f"--mu must be > 0, got {args.mu}"
        raise EstimationError(msg)
    from slipguard.estimation.exploration import mu_warning

    if warning := mu_warning(args.mu, "--mu"):
        print(f"slipguard detect: warning: {warning}", file=sys.stderr)
    contact = load_scenario(args.contact).contact
    chunk_rows = _chunk_rows(args)
    if chunk_rows:
        return _run_chunked(args, contact, chunk_rows)
    from slipguard.estimation.detector import detect
    from slipguard.evaluation.scores import rising_edges

    log = log_from_args(args.log, args)
    if log.t_start >= EPOCH_MIN:  # lost samples are in the fault report below
        print(f"slipguard detect: {shift_note(log.source, log.t_start)}", file=sys.stderr)
    extra = {} if args.dither_frequency is None else {"dither_frequency": args.dither_frequency}
    result = detect(
        log, contact, mu=args.mu, method=args.method, noise=args.noise, timing=args.timing, sliding=True, **extra
    )
    columns = {
        "t": result.t,
        "residual": result.residual,
        "statistic": result.statistic,
        "alarm": result.alarm.astype("int8"),
        "sliding": result.sliding.astype("int8"),
        "slip_velocity": result.slip_velocity,
        "slip_displacement": result.slip_displacement,
    }
    if args.method == "dither":
        columns.update({"mu_hat": result.mu_hat, "mu_std": result.mu_std, "tellable": result.tellable.astype("int8")})
    write_table(args.output, columns)
    if args.plot:
        result.plot(args.plot)
    edges = rising_edges(result.alarm)
    first = f", first at t = {result.t[edges[0]]:.3f} s" if edges.size else ""
    print(
        f"{args.log}: {len(result)} samples, method {args.method}, noise {1e3 * result.noise:.2f} mN, "
        f"{edges.size} alarm(s){first} -> {args.output}"
    )
    _print_sliding(args.log, result.t, result.sliding, float(result.slip_displacement[-1]))
    _print_clock(args.log, result.clock, result.jitter)
    if args.method == "dither":
        _print_dither(args.log, result)
    print(f"{args.log}: sensor faults: {result.faults()}")
    for start, length in result.gaps[:5].tolist():
        print(f"  gap at t = {start:.3f} s, {1e3 * length:.1f} ms without data")
    if len(result.gaps) > 5:
        print(f"  ... and {len(result.gaps) - 5} more gap(s)")
    if result.fast_modes:
        fastest = max(-lam.real for lam in result.fast_modes)
        dt = float(result.t[-1] - result.t[0]) / max(len(result) - 1, 1)
        print(
            f"{args.log}: model reduced: {len(result.fast_modes)} mode(s) of the contact decay faster than the "
            f"sampling resolves (up to {fastest:.3g} /s, {fastest * dt:.3g} e-folds per sample) and are held "
            "quasi-static"
        )
    return 0


def _print_sliding(log: str, t: Any, sliding: Any, displacement: float) -> None:
    """Say how long the contact was estimated to slide, and how far."""
    import numpy as np

    on = np.asarray(sliding, dtype=bool)
    spans = int(np.count_nonzero(on & ~np.concatenate(([False], on[:-1]))))
    dt = float(t[-1] - t[0]) / max(len(t) - 1, 1)
    how_far = "not estimated" if np.isnan(displacement) else f"{1e3 * displacement:.3f} mm (estimated)"
    print(f"{log}: sliding {spans} time(s), {on.sum() * dt:.3f} s in all, slip displacement {how_far}")


def _print_dither(log: str, result: Any) -> None:
    """What the dither method read: the frequency, fn's amplitude there, where it could tell, mu_hat while sliding."""
    import numpy as np

    told = float(np.mean(result.tellable))
    sliding = result.sliding
    mu = f", mu_hat {np.nanmedian(result.mu_hat):.4f} (median while sliding)" if sliding.any() else ""
    print(
        f"{log}: dither at {result.dither_frequency:.4g} Hz, fn amplitude {1e3 * result.dither_amplitude:.3g} mN; "
        f"sliding told from stuck on {100 * told:.0f} % of the samples, sliding on {int(sliding.sum())}{mu}"
    )
    if told < 1.0:
        print(
            f"{log}: where tellable = 0 (the lock-in settling, a load step, a ring) fn's variation was too small "
            "against ft's noise and the force beside the dither frequency to tell: those samples say stuck"
        )


def _print_clock(log: str, clock: str, jitter: float) -> None:
    """Say how the sample times were taken, unless they were regular."""
    if clock == "grid":
        print(
            f"{log}: clock grid: the time stamps jitter around a regular grid by up to {1e6 * jitter:.0f} us "
            "(stamping noise); the grid's times were used (--timing stamps takes the stamps as they are)"
        )
    elif clock == "irregular":
        print(f"{log}: clock irregular: the sample times fit no regular grid and were taken as they are")


def _chunk_rows(args: argparse.Namespace) -> int:
    """Rows per chunk for this log, or 0 to read it whole."""
    from slipguard.io.logs import CHUNK_ROWS, estimated_rows

    rows: int | None = getattr(args, "chunk_rows", None)
    if rows is not None:
        if rows < 0:
            msg = f"--chunk-rows must be >= 0 (0: read the log whole), got {rows}"
            raise EstimationError(msg)
        if rows and args.plot:
            msg = "--plot draws the whole log, which needs it in memory: leave out --chunk-rows or --plot"
            raise EstimationError(msg)
        return rows
    if args.plot or estimated_rows(args.log) <= AUTO_CHUNK_ROWS:
        return 0
    return CHUNK_ROWS


def _run_chunked(args: argparse.Namespace, contact: Any, chunk_rows: int) -> int:
    """The detector over the log chunk by chunk, the table written as it goes."""
    import sys

    import numpy as np
    from tqdm import tqdm

    from slipguard.cli.log_args import stream_from_args
    from slipguard.estimation.detector import DetectorSettings, SlipDetector, estimate_noise_blocks, nominal_rate
    from slipguard.io.logs import estimated_rows
    from slipguard.io.tables import TableWriter

    stream = stream_from_args(args.log, args, chunk_rows)
    quiet = not sys.stderr.isatty()  # a progress bar only for a person watching
    with tqdm(
        total=estimated_rows(args.log),
        unit="row",
        unit_scale=True,
        file=sys.stderr,
        leave=False,
        disable=quiet,
        desc="check",
    ) as bar:
        stream.scan(bar.update)
    if stream.t_start >= EPOCH_MIN:
        print(f"slipguard detect: {shift_note(args.log, stream.t_start)}", file=sys.stderr)
    if args.method == "dither" and args.dither_frequency is None:
        msg = "a log read in chunks needs the dither's frequency given: pass --dither-frequency HZ (or --chunk-rows 0)"
        raise EstimationError(msg)
    floor = DetectorSettings().noise_floor
    noise = estimate_noise_blocks(stream.ft_blocks, floor) if args.noise is None else max(float(args.noise), floor)
    extra = {} if args.dither_frequency is None else {"dither_frequency": args.dither_frequency}
    detector = SlipDetector(
        contact,
        rate=nominal_rate(np.diff(stream.first_t)),
        mu=args.mu,
        method=args.method,
        noise=noise,
        timing=args.timing,
        sliding=True,
        **extra,
    )
    edges, first, before = 0, None, False
    bar = tqdm(
        total=stream.n, unit="sample", unit_scale=True, file=sys.stderr, leave=False, disable=quiet, desc="detect"
    )
    with bar, TableWriter(args.output) as out:
        for chunk in stream.chunks():
            residual, statistic, alarm = detector.update_many(chunk.ft, chunk.fn, chunk.base, chunk.t)
            assert detector.sliding_block is not None  # noqa: S101 - built with sliding=True
            sliding, velocity, disp = detector.sliding_block
            out.write(
                {
                    "t": chunk.t,
                    "residual": residual,
                    "statistic": statistic,
                    "alarm": alarm.astype("int8"),
                    "sliding": sliding.astype("int8"),
                    "slip_velocity": velocity,
                    "slip_displacement": disp,
                }
            )
            rising = np.flatnonzero(alarm & ~np.concatenate(([before], alarm[:-1])))
            if rising.size and first is None:
                first = float(chunk.t[rising[0]])
            edges += rising.size
            before = bool(alarm[-1])
            bar.update(len(chunk))
    at = f", first at t = {first:.3f} s" if first is not None else ""
    print(
        f"{args.log}: {stream.n} samples in chunks of {chunk_rows}, method {args.method}, "
        f"noise {1e3 * noise:.2f} mN, {edges} alarm(s){at} -> {args.output}"
    )
    if detector.clock != "regular":  # chunks are timed online: the grid is taken once 32 stamps in a row fit it
        print(
            f"{args.log}: clock {detector.clock} at the last sample (online: the grid is used once the stamps "
            "stay on it)"
        )
    if args.method == "kf":
        print(
            f"{args.log}: sensor faults: {detector.lost} lost sample(s), {detector.outliers} outlier(s), "
            f"filters restarted {detector.restarts} time(s)"
        )
    return 0
