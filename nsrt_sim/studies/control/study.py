"""The control study: each feed-forward variant on each motion, run on the MuJoCo plant, and
the gain of each model term (docs/control-notes.md).

A run is :func:`nsrt_sim.driver.simulate` (through :func:`nsrt_sim.engines.run`, engine
``mujoco-forward``, model ``upu`` with the screw drive train) commanded with
:func:`nsrt_sim.studies.control.feedforward.command`: setpoints and start state from the
MuJoCo exact inverse, the motor torques from the variant; its figures are
:func:`nsrt_sim.studies.control.metrics.run_metrics`.

The gain of a model term is the decrease of a figure from the next simpler variant to the
one with the term (:data:`TERMS`). It is reported as "no measurable gain" when its magnitude
is at most the larger of one encoder count through gear and screw, ``p / (N counts)`` of
leg length (:func:`count_um`), and the run-to-run floor: runs repeat bit for bit, so the
floor is measured as the change of the figure when the plant's timestep is halved (the
``mujoco`` variant, :func:`floor_item`), the part of a figure the integration does not
resolve.

The runs are work items on :func:`nsrt_sim.jobs.executors.run_items`; completed items are
kept when the run is interrupted (:class:`ControlRun` ``complete`` False).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nsrt_sim import engines
from nsrt_sim.jobs import executors
from nsrt_sim.kinematics import fk
from nsrt_sim.params import PlatformParams, load_params

from . import compliant as cmp
from . import feedforward as ffm
from .feedforward import ControlError
from .metrics import (
    SCALARS,
    orientation_error_urad,
    run_metrics,
    time_weights,
    vertex_error_um,
)
from .motions import MOTIONS, cached_motion

#: (term, next simpler variant, variant with the term): the model ladder whose gains the
#: study reports.
TERMS = (("passive rotation", "simplified", "complete"),
         ("cylinder spin", "complete", "exact"),
         ("moving base", "exact-held-base", "exact"),
         ("drive train", "exact-no-drive", "exact"),
         ("passive-rotation command", "uncompensated", "exact"),
         ("deflection correction", "exact", "deflection-corrected"))
#: Figures whose gains are reported (the dynamic ones on the compliant plant only).
GAIN_FIGURES = ("rms_vertex_error_um", "max_vertex_error_um")
#: The compliant plant's dynamic figures (against the quasi-static equilibrium).
DYNAMIC = ("rms_dynamic_vertex_error_um", "max_dynamic_vertex_error_um")
#: Encoder counts per motor revolution when the parameter set gives none.
#: ESTIMATE: a 17-bit single-turn absolute encoder, usual on servo motors of the [motor]
#: table's frame size.
DEFAULT_COUNTS_PER_REV = 2 ** 17
#: Tracking-error limits of a run (m, rad): far above any variant's error, so that a run
#: without feed-forward finishes and is measured rather than taken as unstable.
MAX_POSITION_ERROR, MAX_ORIENTATION_ERROR = 0.05, 0.05
#: The plants the study runs on.
PLANTS = ("rigid", "compliant")
#: The label of the floor item's variant (``mujoco`` at half the timestep).
FLOOR = "floor"


@dataclass(frozen=True)
class ControlConfig:
    """What the study runs.

    Attributes
    ----------
    params_file : str, parameter file (path or shipped name)
    motions : names of :data:`nsrt_sim.studies.control.motions.MOTIONS`
    variants : names of :data:`nsrt_sim.studies.control.feedforward.VARIANTS`
    servo_frequency : Hz, PD bandwidth (None: the forward run's default)
    damping_ratio : PD damping ratio (None: the forward run's default)
    counts_per_rev : encoder counts per motor revolution, for the one-count threshold (None:
        the ``[servo]`` table's, else :data:`DEFAULT_COUNTS_PER_REV`)
    servo : ((field, value), ...) overrides of the parameter set's ``[servo]`` table
        (:class:`nsrt_sim.params.servo.ServoSpec` fields)
    plant : "rigid" (:func:`nsrt_sim.driver.simulate`) or "compliant" (the legs' springs,
        :func:`nsrt_sim.driver.simulate_elastic`; :mod:`.compliant`)
    digital : run the digital servo of the ``[servo]`` table (``simulate(..., servo=)``;
        ``servo_frequency``, ``damping_ratio`` and ``counts_per_rev`` then set its
        bandwidth, damping ratio and encoder); False, or a set without the table: the
        forward run's continuous PD
    """

    params_file: str
    motions: tuple[str, ...] = MOTIONS
    variants: tuple[str, ...] = ffm.VARIANTS
    servo_frequency: float | None = None
    damping_ratio: float | None = None
    counts_per_rev: int | None = None
    servo: tuple[tuple[str, float], ...] = ()
    plant: str = "rigid"
    digital: bool = True

    def check(self) -> PlatformParams:
        """The parameter set, after checking every field (ControlError naming it)."""
        if self.plant not in PLANTS:
            raise ControlError(f"unknown plant {self.plant!r} (known: {', '.join(PLANTS)})")
        bad = [m for m in self.motions if m not in MOTIONS]
        if bad or not self.motions or len(set(self.motions)) != len(self.motions):
            raise ControlError(f"motions {','.join(self.motions)!r}: give each of "
                               f"{', '.join(MOTIONS)} at most once, at least one")
        if cmp.CORRECTED in self.variants and self.plant != "compliant":
            raise ControlError(f"variant {cmp.CORRECTED} runs on the compliant plant only "
                               "(--plant compliant)")
        rest = [v for v in self.variants if v != cmp.CORRECTED]
        if rest or not self.variants:
            ffm.check_variants(rest)
        if self.variants.count(cmp.CORRECTED) > 1:
            ffm.check_variants(self.variants)  # the repeat's error
        for name in ("servo_frequency", "damping_ratio"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)
                                      and v > 0):
                raise ControlError(f"{name} must be a positive number, got {v!r}")
        c = self.counts_per_rev
        if c is not None and (isinstance(c, bool) or not isinstance(c, int) or c < 1):
            raise ControlError(f"counts_per_rev must be an integer >= 1, got {c!r}")
        params = load_params(self.params_file)
        if params.drive is None or params.motor is None:
            raise ControlError(f"parameter set {params.name} needs [drive] and [motor] "
                               "tables: the study commands motor torques")
        if self.plant == "compliant":
            cmp.check_compliant(params, self.variants)
        try:
            spec = servo_spec(params, self)
        except ControlError:
            raise
        except ValueError as e:  # ServoSpec's own check of the overridden fields
            raise ControlError(str(e)) from None
        _check_nyquist(spec)
        return params


@dataclass
class ControlRun:
    """The study's outcome (filled as items complete).

    Attributes
    ----------
    config : ControlConfig
    metrics : {(motion, variant): RunMetrics.to_dict() + timestep_s, wall_time_s}
    series : {(motion, variant): (t (N,) s, vertex error (N,) um, orientation error (N,)
        urad)}
    floors : {motion: {figure: floor}}, the timestep-halving change of each scalar figure
    motion_names : {motion: the motion's descriptive name}
    failed : {(motion, variant or FLOOR): the error} of the runs whose plant went unstable
    complete : every item ran
    """

    config: ControlConfig
    metrics: dict[tuple[str, str], dict[str, Any]] = field(default_factory=dict)
    series: dict[tuple[str, str], tuple[np.ndarray, ...]] = field(default_factory=dict)
    floors: dict[str, dict[str, float]] = field(default_factory=dict)
    motion_names: dict[str, str] = field(default_factory=dict)
    failed: dict[tuple[str, str], str] = field(default_factory=dict)
    complete: bool = False
    wall_time_s: float = 0.0


def counts_per_rev(params: PlatformParams, config: ControlConfig) -> float:
    """The encoder counts per motor revolution of the study: the configuration's, else the
    ``[servo]`` table's, else :data:`DEFAULT_COUNTS_PER_REV`."""
    if config.counts_per_rev is not None:
        return config.counts_per_rev
    servo = getattr(params, "servo", None)
    if servo is not None and servo.counts_per_rev is not None:
        return servo.counts_per_rev
    return DEFAULT_COUNTS_PER_REV


def default_variants(plant: str) -> tuple[str, ...]:
    """The variants run by default on ``plant``: every one it can run."""
    if plant == "compliant":
        return (*(v for v in ffm.VARIANTS if v not in cmp.RIGID_ONLY), cmp.CORRECTED)
    return ffm.VARIANTS


def count_um(params: PlatformParams, counts: float) -> float:
    """um, one motor-encoder count as leg length: ``1e6 p / (N counts)``."""
    d = params.drive
    return 1e6 * d.screw_lead / (d.gear_ratio * counts)


def _simulate(params: PlatformParams, motion, cmd: tuple, config: ControlConfig,
              timestep: float | None = None):
    """One run of the rigid plant (the compliant one: :func:`_simulate_compliant`)."""
    opts: dict[str, Any] = {"feedforward": cmd[0], "feedforward_torque": cmd[1],
                            "max_position_error": MAX_POSITION_ERROR,
                            "max_orientation_error": MAX_ORIENTATION_ERROR}
    if config.servo_frequency is not None:
        opts["servo_frequency"] = config.servo_frequency
    if config.damping_ratio is not None:
        opts["damping_ratio"] = config.damping_ratio
    from nsrt_sim.multibody.forward_model import DEFAULT_TIMESTEP

    spec = servo_spec(params, config)
    if spec is not None:
        opts["servo"] = spec
        if timestep is None and spec.period < DEFAULT_TIMESTEP:
            # the largest timestep that divides the servo period
            timestep = spec.period / math.ceil(spec.period / DEFAULT_TIMESTEP * (1 - 1e-12))
    if timestep is not None:
        opts["timestep"] = timestep
    return engines.run("mujoco-forward", "upu", params, motion, drive="table", **opts)


def _simulate_compliant(params: PlatformParams, motion, table: np.ndarray,
                        config: ControlConfig, timestep: float | None = None):
    """One run of the compliant plant (:func:`nsrt_sim.driver.simulate_elastic`)."""
    from nsrt_sim.multibody.forward_model import DEFAULT_TIMESTEP

    opts: dict[str, Any] = {"feedforward_torque": table}
    for name in ("servo_frequency", "damping_ratio"):
        if getattr(config, name) is not None:
            opts[name] = getattr(config, name)
    spec = servo_spec(params, config)
    h = DEFAULT_TIMESTEP if timestep is None else timestep
    if spec is not None:
        opts["servo"] = spec
        if spec.period < h:
            h = spec.period / math.ceil(spec.period / h * (1 - 1e-12))
    return engines.elastic_forward()(params, motion, timestep=h, **opts)


def _check_nyquist(spec) -> None:
    """ControlError when the digital servo's bandwidth is not below its Nyquist frequency.

    A loop sampled at ``rate`` sees nothing above ``rate / 2`` (the sampling theorem), so a
    PD bandwidth at or above it cannot be what the servo does: the held torque saturates and
    the run's figures describe an unstable loop, not the feed-forward.
    """
    if spec is None or spec.bandwidth is None:
        return
    if not spec.bandwidth < spec.rate / 2:
        raise ControlError(f"servo bandwidth {spec.bandwidth:g} Hz must be below the "
                           f"Nyquist frequency of the {spec.rate:g} Hz update rate "
                           f"({spec.rate / 2:g} Hz): lower --bandwidth or raise --rate")


def servo_spec(params: PlatformParams, config: ControlConfig):
    """The digital servo of a run: the ``[servo]`` table with the configuration's overrides
    (:class:`ControlConfig`), or None for the continuous PD (``digital`` False, or no
    ``[servo]`` table). Raises ControlError when overrides are given without a table."""
    from dataclasses import replace

    over = dict(config.servo)
    if config.digital:
        for name, value in (("bandwidth", config.servo_frequency),
                            ("damping_ratio", config.damping_ratio),
                            ("counts_per_rev", config.counts_per_rev)):
            if value is not None:
                over.setdefault(name, value)
    if params.servo is None or not config.digital:
        if config.servo:
            raise ControlError(f"{', '.join(k for k, _ in config.servo)}: the digital servo "
                               f"needs a [servo] table ({params.name} has "
                               f"{'one' if params.servo is not None else 'none'}"
                               f"{', and the run is continuous' if not config.digital else ''})")
        return None
    return replace(params.servo, **over)


def _inverse_and_rotors(params: PlatformParams, motion):
    """The MuJoCo exact inverse of ``motion`` and the rotor hinges' qpos addresses."""
    from nsrt_sim.multibody.forward_model import build_model
    from nsrt_sim.multibody.index import model_index

    inv = engines.run("mujoco-inverse", "upu", params, motion, drive="table")
    return inv, model_index(build_model(params, "upu")).rotor_qpos


def _record(res, motion, vertex: np.ndarray, peak: float, t0: float,
            extra: dict[str, float] | None = None) -> dict[str, Any]:
    """The item record of a run: figures, timestep, wall time, error against time."""
    met = run_metrics(res, motion, vertex, peak).to_dict()
    met.update(timestep_s=res.meta["timestep"], wall_time_s=time.perf_counter() - t0,
               **(extra or {}))
    ev = np.linalg.norm(vertex_error_um(res, motion, vertex), axis=1)
    return {"metrics": met, "motion_name": motion.name,
            "series": (np.array(motion.t), ev, orientation_error_urad(res, motion))}


def _variant_run(params: PlatformParams, motion, inv, rotors, config: ControlConfig,
                 vertex: np.ndarray, variant: str,
                 timestep: float | None = None) -> tuple[Any, dict[str, Any]]:
    """One variant's run and its item record (figures, timestep, error against time)."""
    t0 = time.perf_counter()
    if config.plant == "compliant":
        return _compliant_run(params, motion, inv, config, vertex, variant, timestep, t0)
    ff = ffm.feedforward(params, motion, variant)
    res = _simulate(params, motion, ffm.command(params, inv, ff, rotors), config, timestep)
    return res, _record(res, motion, vertex, params.motor.peak_torque, t0)


def _compliant_run(params: PlatformParams, motion, inv, config: ControlConfig,
                   vertex: np.ndarray, variant: str, timestep: float | None,
                   t0: float) -> tuple[Any, dict[str, Any]]:
    """A run of the compliant plant (:mod:`.compliant`): the absolute figures against the
    desired motion, the dynamic vertex error against the quasi-static equilibrium."""
    from dataclasses import replace

    sag = cmp.sag_along(params, motion)
    run_motion, ff_variant = motion, variant
    if variant == cmp.CORRECTED:
        run_motion, ff_variant = cmp.corrected_motion(params, motion, sag), "exact"
        inv = engines.run("mujoco-inverse", "upu", params, run_motion, drive="table")
        sag = cmp.sag_along(params, run_motion)
    ff = ffm.feedforward(params, run_motion, ff_variant)
    run = _simulate_compliant(params, run_motion, ffm.torque_table(params, ff, inv), config,
                              timestep)
    pos, rot = cmp.platform_pose(run, run_motion)
    res = replace(run.result, extras={**run.result.extras, "platform_position": pos,
                                      "platform_rotation": rot},
                  meta={**run.result.meta, "timestep": run.timestep})
    eq_p, eq_r = cmp.displaced(run_motion, sag)
    dyn = np.linalg.norm(fk.pose_error(pos, rot, eq_p, eq_r, point=vertex).point_um, axis=1)
    w = time_weights(motion.t)
    extra = {"rms_dynamic_vertex_error_um": float(np.sqrt(w @ dyn**2 / w.sum())),
             "max_dynamic_vertex_error_um": float(dyn.max())}
    return res, _record(res, motion, vertex, params.motor.peak_torque, t0, extra)


def run_item(config: ControlConfig, item: tuple[str, str]) -> dict[str, Any]:
    """One work item ``(motion, variant)`` (``variant`` :data:`FLOOR`: :func:`floor_item`):
    the run's figures, its error against time and its timestep. Module-level (it is
    pickled to the workers)."""
    params = load_params(config.params_file)
    name, variant = item
    motion = cached_motion(config.params_file, params.sha256, name)
    vertex = params.workspace.vertex if params.workspace is not None else np.zeros(3)
    inv, rotors = _inverse_and_rotors(params, motion)
    try:
        if variant == FLOOR:
            return floor_item(params, motion, inv, rotors, config, vertex)
        return _variant_run(params, motion, inv, rotors, config, vertex, variant)[1]
    except _plant_failures(config) as e:  # the plant went unstable: a finding, kept
        return {"failed": f"{type(e).__name__}: {e}", "motion_name": motion.name}


def _plant_failures(config: ControlConfig) -> tuple[type[BaseException], ...]:
    """The errors of a plant that went unstable under a variant: the rigid run's
    SimulationError (a tracking error beyond the limits, a MuJoCo warning); the compliant
    run also raises ValueError (a spring beyond its length range) and RuntimeError
    (diverged)."""
    from nsrt_sim.multibody.errors import SimulationError

    if config.plant == "compliant":
        return (SimulationError, ValueError, RuntimeError)
    return (SimulationError,)


def floor_item(params: PlatformParams, motion, inv, rotors, config: ControlConfig,
               vertex: np.ndarray) -> dict[str, Any]:
    """The run-to-run floor of one motion: ``|figure(h / 2) - figure(h)|`` of each scalar
    figure of the ``mujoco`` variant, ``h`` the timestep the run picks; the record of the
    ``mujoco`` run at ``h`` too (``"mujoco"``: it is that variant's item)."""
    a, rec = _variant_run(params, motion, inv, rotors, config, vertex, "mujoco")
    b = _variant_run(params, motion, inv, rotors, config, vertex, "mujoco",
                     timestep=0.5 * a.meta["timestep"])[1]
    ma, mb = rec["metrics"], b["metrics"]
    keys = [*SCALARS, *(k for k in DYNAMIC if k in ma)]
    return {"floor": {k: abs(mb[k] - ma[k]) for k in keys}, "motion_name": motion.name,
            "mujoco": rec}


def work_items(config: ControlConfig) -> list[tuple[str, str]]:
    """(motion, variant) items and one :data:`FLOOR` item per motion, which also gives the
    ``mujoco`` variant's run (:func:`floor_item`)."""
    return [(m, v) for m in config.motions
            for v in (*(v for v in config.variants if v != "mujoco"), FLOOR)]


def study(config: ControlConfig, jobs: int = 1, scheduler: str | None = None,
          progress: bool = True, scratch: str | None = None) -> ControlRun:
    """Run every item of ``config`` (:func:`work_items`) on the executors.

    Parameters
    ----------
    config : ControlConfig
    jobs : int >= 1, worker processes; scheduler : None, "local" or a dask address
    progress : a tqdm bar on stderr
    scratch : a LocalCluster's scratch folder

    Returns
    -------
    ControlRun, ``complete`` True. On Ctrl-C the items done so far are in the
    :class:`ControlRun` attached to the KeyboardInterrupt as ``.partial`` before it is
    re-raised.
    """
    from tqdm import tqdm

    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ControlError(f"--jobs must be an integer >= 1, got {jobs!r}")
    params = config.check()
    for m in config.motions:  # a motion the set cannot run fails before any work
        cached_motion(config.params_file, params.sha256, m)
    out = ControlRun(config)
    items = work_items(config)
    bar = tqdm(total=len(items), unit="run", disable=not progress, desc="control")
    t0 = time.perf_counter()

    def done(item: tuple[str, str], value: dict[str, Any]) -> None:
        out.motion_names[item[0]] = value["motion_name"]
        if "failed" in value:
            out.failed[item] = value["failed"]
        elif item[1] == FLOOR:
            out.floors[item[0]] = value["floor"]
            if "mujoco" in config.variants:
                out.metrics[(item[0], "mujoco")] = value["mujoco"]["metrics"]
                out.series[(item[0], "mujoco")] = value["mujoco"]["series"]
        else:
            out.metrics[item] = value["metrics"]
            out.series[item] = value["series"]
        bar.update(1)

    try:
        executors.run_items(run_item, items, jobs, done, config, scheduler=scheduler,
                            scratch=scratch)
    except KeyboardInterrupt as e:
        out.wall_time_s = time.perf_counter() - t0
        e.partial = out
        raise
    finally:
        bar.close()
    out.complete = True
    out.wall_time_s = time.perf_counter() - t0
    return out


def worst_motion(run: ControlRun) -> str:
    """The motion with the largest max vertex error of the ``exact`` variant (the
    ``mujoco`` one where ``exact`` did not run): where the sensitivity runs."""
    def err_of(m: str) -> float:
        rec = run.metrics.get((m, "exact")) or run.metrics.get((m, "mujoco"))
        return -1.0 if rec is None else rec["max_vertex_error_um"]

    return max(run.config.motions, key=err_of)


def verdict(gain: float, threshold: float) -> str:
    """"gain" when ``gain > threshold``, "loss" when ``gain < -threshold``, else "no
    measurable gain" (module docstring)."""
    if gain > threshold:
        return "gain"
    if gain < -threshold:
        return "loss"
    return "no measurable gain"


def gains(run: ControlRun, params: PlatformParams) -> list[dict[str, Any]]:
    """The gain of each term of :data:`TERMS` on each motion where both its variants ran:
    one record per (motion, term, figure) with the two figures, the gain, the count and
    floor thresholds (um) and the verdict (:func:`verdict`)."""
    count = count_um(params, counts_per_rev(params, run.config))
    out = []
    for motion in run.config.motions:
        floor = run.floors.get(motion)
        for term, simpler, richer in TERMS:
            a, b = run.metrics.get((motion, simpler)), run.metrics.get((motion, richer))
            if a is None or b is None:
                continue
            for fig in (*GAIN_FIGURES, *(k for k in DYNAMIC if k in a)):
                g = a[fig] - b[fig]
                fl = math.nan if floor is None else floor[fig]
                thr = count if floor is None else max(count, fl)
                out.append({"motion": motion, "term": term, "simpler": simpler,
                            "with_term": richer, "figure": fig, "simpler_value": a[fig],
                            "with_term_value": b[fig], "gain": g, "count_um": count,
                            "floor": fl, "verdict": verdict(g, thr)})
    return out
