"""``nsrt-sim control``: the feed-forward variants on the MuJoCo plant, the gain of each model
term and the sensitivity to the servo's settings (:mod:`nsrt_sim.studies.control`)."""

from __future__ import annotations

import argparse
import math

from .common import (
    EXIT_OK,
    CLIError,
    add_executor,
    add_no_plots,
    add_no_progress,
    add_out,
    add_params,
    err,
    output_folder,
    parse_list,
)

NAME = "control"
HELP = "tracking error of the feed-forward variants on the MuJoCo plant, gains, sensitivity"
EPILOG = """examples:
  nsrt-sim control                                   # four motions, every variant, --jobs 2
  nsrt-sim control --motions move,fast --variants none,static,exact
  nsrt-sim control --bandwidth 40 --sensitivity none --out out/ctl40
  nsrt-sim control --sensitivity bandwidth --budget 5
exit code: 0; 2 for bad arguments; 130 after Ctrl-C (the runs done are written)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``nsrt-sim control``, in the order of its --help."""
    from nsrt_sim.studies.control.feedforward import VARIANTS
    from nsrt_sim.studies.control.motions import MOTIONS

    add_params(p)
    add_out(p, "out/control")
    p.add_argument("--motions", default=None, metavar="LIST",
                   help=f"comma-separated, of {', '.join(MOTIONS)} (default: all)")
    p.add_argument("--variants", default=None, metavar="LIST",
                   help=f"comma-separated feed-forward variants, of {', '.join(VARIANTS)} "
                        "(compliant plant: deflection-corrected too, not uncompensated) "
                        "(default: all the plant runs)")
    p.add_argument("--plant", choices=("rigid", "compliant"), default="rigid",
                   help="rigid legs, or the legs' springs of the [stiffness] table (slower; "
                        "adds the dynamic error and the deflection-corrected variant) "
                        "(default: %(default)s)")
    p.add_argument("--continuous", action="store_true",
                   help="the forward run's continuous PD instead of the [servo] table's "
                        "digital servo (no sampling, encoder, saturation or friction)")
    p.add_argument("--bandwidth", type=float, default=None, metavar="HZ",
                   help="servo bandwidth (default: the [servo] table's, else 20 Hz)")
    p.add_argument("--damping-ratio", type=float, default=None, metavar="ZETA",
                   help="servo damping ratio (default: the [servo] table's, else 1)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="digital servo update rate (default: the [servo] table's)")
    p.add_argument("--counts-per-rev", type=int, default=None, metavar="N",
                   help="motor encoder counts per revolution: the digital servo's encoder "
                        "and the one-count threshold of the gains (default: the [servo] "
                        "table's, else 2^17)")
    p.add_argument("--friction-compensation", choices=("on", "off"), default=None,
                   help="digital servo: add the friction law to the command (default: the "
                        "[servo] table's)")
    p.add_argument("--sensitivity", default="bandwidth,rate,counts_per_rev,"
                   "friction_compensation", metavar="LIST",
                   help="settings swept at the worst motion, of bandwidth, rate, "
                        "counts_per_rev, friction_compensation, or 'none' (default: all)")
    p.add_argument("--budget", type=float, default=10.0, metavar="UM",
                   help="largest vertex error allowed in the sensitivity (um; default: "
                        "%(default)s)")
    add_executor(p)
    p.set_defaults(jobs=2)
    add_no_plots(p)
    add_no_progress(p)


def _positive(value: float | None, option: str) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise CLIError(f"{option} must be a positive number, got {value:g}")


def _config(args: argparse.Namespace):
    """The study's configuration from the options (CLIError naming a bad one)."""
    from nsrt_sim.studies.control import motions, study

    for opt, v in (("--bandwidth", args.bandwidth), ("--damping-ratio", args.damping_ratio),
                   ("--rate", args.rate), ("--budget", args.budget)):
        _positive(v, opt)
    if args.counts_per_rev is not None and args.counts_per_rev < 1:
        raise CLIError(f"--counts-per-rev must be >= 1, got {args.counts_per_rev}")
    servo: list[tuple[str, object]] = []
    if args.rate is not None:
        servo.append(("rate", args.rate))
    if args.friction_compensation is not None:
        servo.append(("friction_compensation", args.friction_compensation == "on"))
    return study.ControlConfig(
        params_file=args.params,
        motions=parse_list(args.motions, "--motions") or motions.MOTIONS,
        variants=(parse_list(args.variants, "--variants")
                  or study.default_variants(args.plant)),
        servo_frequency=args.bandwidth, damping_ratio=args.damping_ratio,
        counts_per_rev=args.counts_per_rev, servo=tuple(servo), plant=args.plant,
        digital=not args.continuous)


def _settings(text: str) -> tuple[str, ...]:
    if text.strip() == "none":
        return ()
    return parse_list(text, "--sensitivity") or ()


def run(args: argparse.Namespace) -> int:
    """``nsrt-sim control`` with the parsed ``args``; the exit code."""
    from nsrt_sim.studies.control import report, sensitivity, study

    config = _config(args)
    params = config.check()
    settings = _settings(args.sensitivity)
    sensitivity.check_settings(settings)  # unknown settings fail before any work
    sensitivity.check_budget(args.budget)
    digital = study.servo_spec(params, config) is not None
    kw = {"jobs": args.jobs, "scheduler": args.scheduler, "progress": not args.no_progress}
    with output_folder(args.out, NAME) as folder:
        run_, sens = None, None
        try:
            run_ = study.study(config, **kw)
            if settings:
                sens = sensitivity.sensitivity(config, study.worst_motion(run_), settings,
                                               args.budget, digital, **kw)
        except KeyboardInterrupt as e:  # keep what was done
            part = getattr(e, "partial", None)
            if run_ is None:
                run_ = part
            else:
                sens = part
            if run_ is not None:
                data = report.summary(run_, params, study.gains(run_, params), sens)
                report.write_outputs(args.out, run_, data, plot=False)
                err(f"nsrt-sim: the runs done are in {args.out}")
            raise
        data = report.summary(run_, params, study.gains(run_, params), sens)
        files = report.write_outputs(args.out, run_, data, plot=not args.no_plots)
        folder.finish()
    print(report.format_table(data))
    print(f"files in {args.out}: " + ", ".join(files))
    return EXIT_OK
