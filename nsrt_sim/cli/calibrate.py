"""``nsrt-sim calibrate``: identify the joint centres and homing offsets from measured poses
and write a calibrated parameter file (:mod:`nsrt_sim.studies.calibration`), or choose the
poses to measure (``--select-poses N``)."""

from __future__ import annotations

import argparse
import math
import time

from .calibrate_simulate import DEFAULTS as SIMULATE_DEFAULTS
from .calibrate_simulate import EPILOG as SIMULATE_EPILOG
from .calibrate_simulate import add_simulate_arguments, run_simulate
from .common import EXIT_OK, CLIError, add_no_plots, add_out, add_params, output_folder

NAME = "calibrate"
HELP = "identify the joints and homing offsets from measured poses (kinematic calibration)"
EPILOG = """examples:
  nsrt-sim calibrate --select-poses 50 --out out/cal       # poses to measure (CSV)
  nsrt-sim calibrate measured.csv --params nsrt -o nsrt_calibrated.toml
  nsrt-sim calibrate measured.csv -o cal.toml --prior nsrt_tolerances --out out/cal
  nsrt-sim calibrate measured.csv -o cal.toml --encoder motor
--encoder motor: the leg lengths in the file are read from the motor angle alone, without
the passive-rotation compensation; the model then adds -(p / 2 pi)(phi - phi_0) (p the
screw lead, phi the piston's passive rotation at the pose, phi_0 at home).
""" + SIMULATE_EPILOG


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``nsrt-sim calibrate``, in the order of its --help."""
    p.add_argument("measurements", nargs="?", default=None, metavar="MEASUREMENTS.csv",
                   help="measured poses with their indicated leg lengths (docs/guide/"
                        "calibrate.md); not with --select-poses")
    add_params(p)
    p.add_argument("--targets", default=None, metavar="TARGETS.toml",
                   help="target mode: the targets' coordinates and the base datum "
                        "(default: MEASUREMENTS with the suffix .toml)")
    p.add_argument("-o", "--output", default=None, metavar="CALIBRATED.toml",
                   help="the calibrated parameter file to write (required with "
                        "MEASUREMENTS)")
    add_out(p, "out/calibrate", help="report folder (default: %(default)s)")
    p.add_argument("--encoder", default="controller", choices=("controller", "motor"),
                   help="what the indicated lengths are: the controller's (compensated for "
                        "the passive rotation) or the motor angle's alone (default: "
                        "%(default)s)")
    p.add_argument("--prior", default=None, metavar="TOL.toml",
                   help="tolerance spec: maximum a posteriori with its base_joint and "
                        "platform_joint sigmas, and leg_length with homing for the offsets "
                        "(needs the noise: the file's noise columns or --noise)")
    p.add_argument("--noise", type=float, default=None, metavar="M",
                   help="standard deviation (m) of each leg residual (target mode: target "
                        "coordinate) when the file has no noise columns (default: from the "
                        "residuals; --select-poses: 1e-5)")
    p.add_argument("--outlier-sigma", type=float, default=3.0, metavar="K",
                   help="flag poses with a residual beyond K sigma (default: %(default)s)")
    p.add_argument("--folds", type=int, default=5, metavar="K",
                   help="cross-validation folds, 0 for none (default: %(default)s)")
    p.add_argument("--select-poses", type=int, default=None, metavar="N",
                   help="choose N poses to measure over the whole stroke; writes "
                        "calibration_poses.csv in --out")
    p.add_argument("--index", default="product", choices=("product", "min", "condition"),
                   help="observability index of --select-poses (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="seed of the candidate poses")
    add_no_plots(p)
    add_simulate_arguments(p)


#: Options of one mode only, with their defaults: (option, attribute, default, the modes
#: that take it: "select" --select-poses, "file" MEASUREMENTS, "simulate" --simulate).
_MODE_OPTIONS = (
    ("-o", "output", None, ("file",)),
    ("--targets", "targets", None, ("file",)),
    ("--prior", "prior", None, ("file",)),
    ("--encoder", "encoder", "controller", ("file",)),
    ("--outlier-sigma", "outlier_sigma", 3.0, ("file",)),
    ("--folds", "folds", 5, ("file",)),
    ("--index", "index", "product", ("select",)),
    ("--noise", "noise", None, ("file", "select")),
    ("--seed", "seed", 0, ("select", "simulate")),
    ("--draws", "draws", SIMULATE_DEFAULTS["draws"], ("simulate",)),
    ("--poses", "poses", list(SIMULATE_DEFAULTS["poses"]), ("simulate",)),
    ("--noise-um", "noise_um", list(SIMULATE_DEFAULTS["noise_um"]), ("simulate",)),
    ("--rotation-noise", "rotation_noise", SIMULATE_DEFAULTS["rotation_noise"],
     ("simulate",)),
    ("--elevation", "elevation", f"{SIMULATE_DEFAULTS['elevation']:g}", ("simulate",)),
    ("--chunk-size", "chunk_size", SIMULATE_DEFAULTS["chunk_size"], ("simulate",)),
    ("--jobs", "jobs", 1, ("simulate",)),
    ("--scheduler", "scheduler", None, ("simulate",)),
    ("--resume", "resume", False, ("simulate",)),
    ("--no-progress", "no_progress", False, ("simulate",)),
)


def check_mode_options(args: argparse.Namespace) -> None:
    """CLIError for an option given in a mode that does not use it (it would be ignored):
    the modes are --select-poses N, MEASUREMENTS.csv and --simulate SPEC."""
    modes = [m for m, on in (("select", args.select_poses is not None),
                             ("simulate", args.simulate is not None),
                             ("file", args.measurements is not None)) if on]
    if len(modes) > 1:
        names = {"select": "--select-poses N", "simulate": "--simulate SPEC",
                 "file": "MEASUREMENTS.csv"}
        raise CLIError(f"give one of {', '.join(names.values())}, not "
                       f"{' and '.join(names[m] for m in modes)}")
    mode = modes[0] if modes else "file"
    for option, attr, default, used in _MODE_OPTIONS:
        if mode not in used and getattr(args, attr, default) != default:
            where = {"select": "--select-poses", "simulate": "--simulate",
                     "file": "a calibration of MEASUREMENTS.csv"}
            raise CLIError(f"{option} is not used by {where[mode]} (it applies to "
                           f"{' and '.join(where[u] for u in used)})")


def _check(args: argparse.Namespace) -> None:
    if args.noise is not None and not (math.isfinite(args.noise) and args.noise > 0):
        raise CLIError(f"--noise {args.noise}: must be a length > 0 m")
    if not (math.isfinite(args.outlier_sigma) and args.outlier_sigma > 0):
        raise CLIError(f"--outlier-sigma {args.outlier_sigma}: must be > 0")
    if args.folds < 0 or args.folds == 1:
        raise CLIError(f"--folds {args.folds}: must be 0 (none) or >= 2")
    if args.seed < 0:
        raise CLIError(f"--seed {args.seed}: must be >= 0")
    if args.select_poses is not None:
        if args.measurements is not None:
            raise CLIError("give MEASUREMENTS.csv or --select-poses N, not both")
        if args.select_poses < 7:
            raise CLIError(f"--select-poses {args.select_poses}: need at least 7 poses "
                           "(each leg has 7 parameters)")
        _check_most(args.select_poses, "--select-poses")
        return
    if args.measurements is None:
        raise CLIError("give MEASUREMENTS.csv (or --select-poses N)")
    if args.output is None:
        raise CLIError("give -o CALIBRATED.toml, the calibrated parameter file to write")


def _check_most(n: int, option: str) -> None:
    from nsrt_sim.studies.calibration.poses import DEFAULT_CANDIDATES, MAX_SELECTED

    if n > MAX_SELECTED:
        raise CLIError(f"{option} {n}: at most {MAX_SELECTED} poses (half of the "
                       f"{DEFAULT_CANDIDATES} candidate poses the selection chooses from)")


def _select(args: argparse.Namespace, params) -> int:
    from nsrt_sim import outputs
    from nsrt_sim.kinematics import fk
    from nsrt_sim.kinematics.rotations import rpy_to_matrix
    from nsrt_sim.studies.calibration import poses
    from nsrt_sim.studies.calibration.measurements import LEG_COLUMNS, POSE_COLUMNS

    noise = 1e-5 if args.noise is None else args.noise
    sel = poses.select_poses(params, args.select_poses, index=args.index, seed=args.seed,
                             noise=noise)
    lengths = fk.leg_lengths(params.base_joints, params.platform_joints, sel.pose[:, :3],
                             rpy_to_matrix(sel.pose[:, 3:])) - params.leg_length_offset
    # its own manifest: a later calibration in the same folder keeps the pose list
    with output_folder(args.out, f"{NAME}-poses") as folder:
        outputs.write_csv_table(f"{args.out}/calibration_poses.csv",
                                list(POSE_COLUMNS) + list(LEG_COLUMNS),
                                [[*q, *ln] for q, ln in zip(sel.pose, lengths, strict=True)])
        folder.finish()
    print(f"{args.select_poses} poses, {args.index} index {sel.index:.4g} (random poses: "
          f"{sel.random_index:.4g}), noise {noise:g} m")
    print(f"predicted standard error: parameters max {1e6 * sel.standard_error.max():.2f} um"
          + (f", vertex over the workspace corners max {1e6 * sel.vertex_error.max():.2f} um"
             if sel.vertex_error.size else ""))
    print(f"files in {args.out}: calibration_poses.csv (the commanded indicated lengths "
          "beside each pose)")
    return EXIT_OK


def run(args: argparse.Namespace) -> int:
    """``nsrt-sim calibrate`` with the parsed ``args``; the exit code."""
    from nsrt_sim.params import load_params

    check_mode_options(args)
    if args.simulate is not None:
        for n in args.poses:
            _check_most(n, "--poses")
        return run_simulate(args)
    _check(args)
    params = load_params(args.params)
    if args.select_poses is not None:
        return _select(args, params)
    from nsrt_sim.outputs import check_output_file
    from nsrt_sim.params.tolerances import load_tolerances
    from nsrt_sim.studies.calibration import identify, read_measurements
    from nsrt_sim.studies.calibration import report as cal_report
    from nsrt_sim.studies.calibration.toml_out import write_calibrated

    check_output_file(args.output, "-o", [("--params", params.source),
                                          ("MEASUREMENTS", args.measurements),
                                          ("--targets", args.targets)])
    m = read_measurements(args.measurements, args.targets)
    prior = None if args.prior is None else load_tolerances(_shipped(args.prior))
    options = {"prior": prior, "outlier_sigma": args.outlier_sigma,
               "encoder": args.encoder, "noise": args.noise}
    cal = identify(params, m, **options)
    with output_folder(args.out, NAME) as folder:
        rep = cal_report.report(params, m, cal, folds=args.folds or None, **options)
        files = cal_report.write_report(args.out, rep, cal, plot=not args.no_plots)
        note = (f"calibrated from {args.measurements} on "
                f"{time.strftime('%Y-%m-%d %H:%M:%S %z')} by nsrt-sim calibrate "
                f"(nominal set {params.source}, encoder {args.encoder})\n"
                + ("frame: base joints in the base frame of the base targets' known "
                   "coordinates, platform joints in the frame of the platform targets' "
                   "coordinates\n" if m.target_mode else
                   "frame: base joints in the base frame the measured poses are given in, "
                   "platform joints in the platform frame they define\n")
                + "[home] leg_length_offset: true leg length = indicated + offset")
        write_calibrated(args.output, params, cal.params, note)
        folder.finish()
    print(cal_report.format_report(rep))
    print(f"calibrated parameter file: {args.output}")
    print(f"files in {args.out}: " + ", ".join(files))
    return EXIT_OK


def _shipped(path: str) -> str:
    from nsrt_sim.params import shipped_path

    return str(shipped_path(path))
