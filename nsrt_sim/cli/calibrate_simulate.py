"""``nsrt-sim calibrate --simulate SPEC``: the calibration study
(:mod:`nsrt_sim.studies.calibration.simulate`), its options and its run; the ``calibrate``
command adds these options (:func:`add_simulate_arguments`) and hands a ``--simulate`` run
here (:func:`run_simulate`)."""

from __future__ import annotations

import argparse

from .common import EXIT_OK, CLIError, add_executor, add_no_progress, output_folder

#: The study's defaults as the parser shows them: those of
#: :mod:`nsrt_sim.studies.calibration.simulate` (``DEFAULT_DRAWS``, ``DEFAULT_POSES``,
#: ``DEFAULT_NOISE_UM``, ``DEFAULT_ROTATION_NOISE_URAD_PER_UM``, ``DEFAULT_ELEVATION_DEG``,
#: ``DEFAULT_CHUNK``; a test holds them equal), kept here so that building the parser
#: does not import the study (scipy, pyarrow).
DEFAULTS = {"draws": 200, "poses": (12, 25, 50), "noise_um": (5.0, 10.0, 20.0),
            "rotation_noise": 1.0, "elevation": 90.0, "chunk_size": 10}

#: Lines for the ``calibrate`` command's epilog.
EPILOG = """  nsrt-sim calibrate --simulate nsrt_tolerances --jobs 2 --out out/calsim
  nsrt-sim calibrate --simulate nsrt_tolerances --poses 25 50 100 --noise-um 2 10
  nsrt-sim calibrate --simulate nsrt_tolerances --draws 1000 --resume --out out/calsim
--simulate: draws true platforms from the tolerance spec, simulates the tracker
measurements at the selected poses, calibrates each and reports the true vertex error over
the spec's evaluation poses before and after (docs/guide/calibrate.md)."""


def add_simulate_arguments(p: argparse.ArgumentParser) -> None:
    """The ``--simulate`` options of ``nsrt-sim calibrate`` (``--seed`` and ``--out`` and
    ``--no-plots`` are the command's own)."""
    d = DEFAULTS
    g = p.add_argument_group("calibration study (--simulate)")
    g.add_argument("--simulate", default=None, metavar="SPEC",
                   help="run the calibration study on a tolerance spec (or a shipped "
                        "spec's name: nsrt_tolerances) instead of calibrating a file")
    g.add_argument("--draws", type=int, default=d["draws"], metavar="N",
                   help="simulated platforms (default: %(default)s)")
    g.add_argument("--poses", type=int, nargs="+", default=list(d["poses"]),
                   metavar="N", help="numbers of measurement poses (default: "
                                     + " ".join(map(str, d["poses"])) + ")")
    g.add_argument("--noise-um", type=float, nargs="+", default=list(d["noise_um"]),
                   metavar="UM", help="tracker noises, um per position coordinate "
                   "(1 sigma; default: " + " ".join(f"{s:g}" for s in d["noise_um"]) + ")")
    g.add_argument("--rotation-noise", type=float,
                   default=d["rotation_noise"], metavar="URAD_PER_UM",
                   help="orientation noise per position noise, urad per um, per roll, "
                        "pitch, yaw (default: %(default)s)")
    g.add_argument("--elevation", default=f"{d['elevation']:g}", metavar="DEG",
                   help="measurement elevation (deg), the gravity sag with a [stiffness] "
                        "table; 'none': unloaded (default: %(default)s)")
    g.add_argument("--chunk-size", type=int, default=d["chunk_size"], metavar="N",
                   help="draws per work item and per Parquet file (default: %(default)s)")
    add_executor(g)
    g.add_argument("--resume", action="store_true",
                   help="keep the chunks already completed in --out and run the rest")
    add_no_progress(g)


def _elevation(text: str) -> float | None:
    if text.strip().lower() == "none":
        return None
    try:
        return float(text)
    except ValueError:
        raise CLIError(f"--elevation {text}: give an angle in deg or 'none'") from None


def run_simulate(args: argparse.Namespace) -> int:
    """``nsrt-sim calibrate --simulate`` with the parsed ``args``; the exit code."""
    from nsrt_sim.jobs import executors
    from nsrt_sim.studies.calibration import simulate as cs

    if getattr(args, "measurements", None) is not None or getattr(args, "output", None):
        raise CLIError("--simulate SPEC runs the study: give no MEASUREMENTS.csv nor -o")
    executors.check_options(args.jobs, args.scheduler)
    config = cs.SimulateConfig(poses=tuple(args.poses), noise_um=tuple(args.noise_um),
                               rotation_noise_urad_per_um=args.rotation_noise,
                               elevation_deg=_elevation(args.elevation), seed=args.seed)
    study = cs.make_study(args.simulate, config)
    with output_folder(args.out, "calibrate") as folder:
        outcome = cs.run_simulation(study, args.out, args.draws, chunk_size=args.chunk_size,
                                    jobs=args.jobs, scheduler=args.scheduler,
                                    resume=args.resume, plot=not args.no_plots,
                                    progress=not args.no_progress)
        folder.finish()
    print(cs.format_summary(outcome.summary))
    r = outcome.run
    print(f"{r['draws_computed']} draws computed in {r['chunks_computed']} chunks "
          f"({r['chunks_resumed']} resumed) on {r['executor']}: {r['wall_time_s']:.3g} s "
          f"wall, {r['worker_cpu_time_s']:.3g} s worker CPU")
    print(f"files in {outcome.out}: calibration_study.json, calibration_study.csv, run.json, "
          "draws/" + ("" if args.no_plots else ", calibration_study.png"))
    return EXIT_OK
