"""Speed of mera's batch paths, each measured side by side with what a user would otherwise run.

    python benchmarks/run.py            # the full run (a few minutes on 2 cores)
    python benchmarks/run.py --quick    # a smoke run: smaller n, fewer repeats (~30 s)
    python benchmarks/run.py --json     # a JSON list of records instead of the table

Every figure is the median of repeats; the vectorised call and its baseline run in the same
process, alternately, on the same inputs. A baseline that would take minutes is timed on a
subset of the postures and scaled linearly to the same n (the record's ``notes`` say so). Each
record: ``name, n, seconds, baseline, baseline_seconds, speedup`` plus ``target``, ``met``,
``notes`` and the machine. See BENCHMARKS.md for the figures and how to read them.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path
import tracemalloc
from dataclasses import dataclass

import numpy as np

from mera.design import resolve_design
from mera.analysis.extension import extension_path

# the FEM oracle (tests/_opensees_oracle.py) is a test helper, not part of the package
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


@dataclass(frozen=True)
class Plan:
    n: int  # postures of the vectorised benchmarks
    loop_n: int  # postures of a per-posture Python loop (scaled to n)
    fem_linear_n: int  # postures of OpenSees linear (scaled to n)
    fem_corot_n: int  # postures of the 100-point curve solved by OpenSees corotational
    repeats: int  # repeats of the vectorised calls
    base_repeats: int  # repeats of the baselines
    memory_n: tuple[int, int]  # postures of the two memory runs
    memory_chunk: int
    statics_n: tuple[int, int]  # postures of the two solve_statics throughput rows


FULL = Plan(
    n=100_000,
    loop_n=2000,
    fem_linear_n=50,
    fem_corot_n=100,
    repeats=7,
    base_repeats=3,
    memory_n=(1_000_000, 10_000_000),
    memory_chunk=200_000,
    statics_n=(100_000, 1_000_000),
)
QUICK = Plan(
    n=10_000,
    loop_n=200,
    fem_linear_n=5,
    fem_corot_n=5,
    repeats=3,
    base_repeats=1,
    memory_n=(100_000, 400_000),
    memory_chunk=50_000,
    statics_n=(10_000, 100_000),
)


# ---- machine and timing ----------------------------------------------------------------------
def machine() -> dict:
    model = "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count()
    return {
        "cores": cores,
        "cpu": model,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
        "OPENBLAS_L2_SIZE": os.environ.get("OPENBLAS_L2_SIZE"),
    }


def side_by_side(fast, slow, repeats: int, base_repeats: int) -> tuple[float, float]:
    """Median seconds of ``fast`` and ``slow``, alternating runs (after one warm-up of fast)."""
    fast()
    t_fast, t_slow = [], []
    for i in range(max(repeats, base_repeats)):
        if i < repeats:
            t = time.perf_counter()
            fast()
            t_fast.append(time.perf_counter() - t)
        if i < base_repeats:
            t = time.perf_counter()
            slow()
            t_slow.append(time.perf_counter() - t)
    return float(np.median(t_fast)), float(np.median(t_slow))


def record(name, n, seconds, baseline, baseline_seconds, *, target, met, notes="") -> dict:
    return {
        "name": name,
        "n": n,
        "seconds": seconds,
        "baseline": baseline,
        "baseline_seconds": baseline_seconds,
        "speedup": (baseline_seconds / seconds) if baseline_seconds and seconds else None,
        "target": target,
        "met": met,
        "notes": notes,
    }


def _met(plan: Plan, time_ok: bool, speed_ok: bool) -> bool:
    """A time target is set for 1e5 postures: a smaller (--quick) run judges the speedup only."""
    return bool(speed_ok and (time_ok or plan.n != 100_000))


def _at(plan: Plan) -> str:
    return "" if plan.n == 100_000 else "; time target (for 1e5) not judged at this n"


def postures(n: int, seed: int = 0):
    """Valid postures over the workspace: base angle 20..170 deg, any tilt that keeps
    0 < q1 < q2 < pi."""
    rng = np.random.default_rng(seed)
    delta = rng.uniform(math.radians(20), math.radians(170), n)
    tilt = rng.uniform(delta / 2 + 1e-3, np.pi - delta / 2 - 1e-3)
    return tilt - delta / 2, tilt + delta / 2


def _fem_available() -> bool:
    try:
        import openseespy.opensees  # noqa: F401
    except Exception:  # noqa: BLE001 - a missing libblas3 raises an ImportError or OSError
        return False
    return True


# ---- the benchmarks --------------------------------------------------------------------------
def bench_statics(plan: Plan, design, fem: bool) -> list[dict]:
    from mera.kinematics import joint_positions
    from mera.statics import solve_statics

    q1, q2 = postures(plan.n)
    load = np.array([0.0, -9.8])

    def fast():
        joint_positions(design, q1, q2)
        solve_statics(design, q1, q2, load)

    def loop():
        for i in range(plan.loop_n):
            joint_positions(design, q1[i], q2[i])
            solve_statics(design, q1[i], q2[i], load)

    t, t_loop = side_by_side(fast, loop, plan.repeats, plan.base_repeats)
    scale = plan.n / plan.loop_n
    out = [
        record(
            f"kinematics+statics, {plan.n:.0e} postures (joint_positions + solve_statics)",
            plan.n,
            t,
            f"per-posture Python loop of the same calls ({plan.loop_n} postures timed, "
            f"scaled x{scale:g})",
            t_loop * scale,
            target="<= 0.5 s for 1e5 postures and >= 100x the loop",
            met=_met(plan, t <= 0.5, t_loop * scale / t >= 100),
            notes="1 kg tip load; random postures, base angle 20-170 deg" + _at(plan),
        )
    ]
    if fem:
        from _opensees_oracle import build_and_solve

        def fem_linear():
            for i in range(plan.fem_linear_n):
                build_and_solve(design, q1[i], q2[i], load)

        t, t_fem = side_by_side(fast, fem_linear, plan.repeats, plan.base_repeats)
        scale = plan.n / plan.fem_linear_n
        out.append(
            record(
                f"kinematics+statics, {plan.n:.0e} postures vs the FEM engine",
                plan.n,
                t,
                f"OpenSeesPy linear solution, one posture per call ({plan.fem_linear_n} postures "
                f"timed, scaled x{scale:g})",
                t_fem * scale,
                target=">= 1000x the FEM engine per posture",
                met=bool(t_fem * scale / t >= 1000),
                notes="tests/_opensees_oracle.build_and_solve, 4 elements per link portion",
            )
        )
    return out


def bench_statics_scale(plan: Plan, design) -> list[dict]:
    """solve_statics alone at two sizes (issue 14: >= 1e6 postures/s at 1e5 and at 1e6
    postures, the 1e6 rate at least half the 1e5 rate in the same run). The issue measures the
    best of 3 calls in one process, so these rows do too (the median is in the notes); the
    sizes alternate, so both see the same machine."""
    from mera.statics import solve_statics

    load = np.array([0.0, -9.8])
    sizes = plan.statics_n
    inputs = {n: postures(n, seed=2) for n in sizes}
    solve_statics(design, *(q[:1000] for q in inputs[sizes[0]]), load)  # warm-up
    times: dict[int, list[float]] = {n: [] for n in sizes}
    for _ in range(3):
        for n in sizes:
            t = time.perf_counter()
            result = solve_statics(design, *inputs[n], load)
            times[n].append(time.perf_counter() - t)
            del result  # the 1e6 outputs are 0.8 GB: free them before the next call
    rates = {n: n / min(times[n]) for n in sizes}
    full = sizes == FULL.statics_n
    small, large = sizes
    out = []
    for n in sizes:
        ok = rates[n] >= 1e6 and (n == small or rates[large] >= 0.5 * rates[small])
        notes = (
            f"{rates[n]:.3g} postures/s (best of 3; median {n / np.median(times[n]):.3g}/s); "
            "1 kg tip load; random postures, base angle 20-170 deg"
        )
        if n == large:
            notes += f"; {rates[large] / rates[small]:.2f}x the {small:.0e} rate"
        if not full:
            notes += "; targets (for 1e5 and 1e6) not judged at this n"
        out.append(
            record(
                f"solve_statics throughput, {n:.0e} postures",
                n,
                min(times[n]),
                None,
                None,
                target=">= 1e6 postures/s"
                + (f", and >= half the {small:.0e} rate" if n == large else ""),
                met=bool(ok) if full else None,
                notes=notes,
            )
        )
    return out


def bench_paper(plan: Plan, design) -> list[dict]:
    from mera.deformation import deform_paper

    q1, q2 = postures(plan.n, seed=1)
    load = np.array([0.0, -9.8])

    def loop():
        for i in range(plan.loop_n):
            deform_paper(design, q1[i], q2[i], load)

    out = []
    for threads in (None, 1):

        def fast(threads=threads):
            deform_paper(design, q1, q2, load, threads=threads)

        t, t_loop = side_by_side(fast, loop, plan.repeats, plan.base_repeats)
        scale = plan.n / plan.loop_n
        label = "default threads (one per core)" if threads is None else "1 thread"
        out.append(
            record(
                f"paper deformation model, {plan.n:.0e} postures (deform_paper, {label})",
                plan.n,
                t,
                f"per-posture Python loop of deform_paper ({plan.loop_n} postures timed, "
                f"scaled x{scale:g})",
                t_loop * scale,
                target="<= 0.5 s for 1e5 postures and >= 100x the loop",
                met=_met(plan, t <= 0.5, t_loop * scale / t >= 100),
                notes="1 kg tip load, the design's clearance (10 um)" + _at(plan),
            )
        )
    return out


def bench_nonlinear(plan: Plan, design, fem: bool) -> list[dict]:
    from mera.deformation.nonlinear import FrameSolver, deform_nonlinear

    q1, q2 = extension_path(design, 100, cluster=True)
    solver = FrameSolver(design)
    picks = np.unique(np.linspace(0, 99, plan.fem_corot_n).round().astype(int))

    failures = {}

    def fem_corot(load=(0.0, 0.0), ga=0.0):
        """OpenSees corotational, posture by posture; with clearance the seated-pin model
        (a fixed point of 3-4 frame solves per posture). Postures it cannot solve (past a
        fold) count with the time they took."""
        from _opensees_oracle import build_and_solve, solve_with_clearance

        failed = 0
        for i in picks:
            try:
                if ga > 0:
                    solve_with_clearance(design, q1[i], q2[i], load, ga, self_weight="nodal")
                else:
                    build_and_solve(
                        design, q1[i], q2[i], load, corotational=True, steps=20, self_weight="nodal"
                    )
            except RuntimeError:
                failed += 1
        failures[(ga, load)] = failed

    out = []
    # the two target rows (self-weight), then the 1 kg payload for the record (no target)
    for ga, load in ((0.0, (0.0, 0.0)), (10e-6, (0.0, 0.0)), (10e-6, (0.0, -9.8))):

        def fast(ga=ga, load=load):
            deform_nonlinear(design, q1, q2, load, ga, solver=solver)

        if fem:
            t, t_fem = side_by_side(
                fast, lambda load=load, ga=ga: fem_corot(load, ga), plan.repeats, plan.base_repeats
            )
            t_fem *= 100 / len(picks)
        else:
            t, _ = side_by_side(fast, lambda: None, plan.repeats, 0)
            t_fem = None
        subset = (
            "all 100 postures"
            if len(picks) == 100
            else f"{len(picks)} postures timed, scaled x{100 / len(picks):g}"
        )
        payload = load[1] != 0
        baseline = (
            "OpenSeesPy corotational, steps=20, one posture per call"
            + (
                f", pins seated in the {ga * 1e6:g} um clearance (solve_with_clearance)"
                if ga > 0
                else ""
            )
            + f" ({subset})"
        )
        failed = failures.get((ga, load), 0)
        out.append(
            record(
                f"nonlinear model, 100-point extension curve, Ga = {ga * 1e6:g} um"
                f"{', 1 kg tip load' if payload else ''} (deform_nonlinear, one batch)",
                100,
                t,
                baseline if fem else None,
                t_fem,
                target=None
                if payload
                else "<= 0.3 s and >= 5x the FEM engine's corotational solution",
                met=None if payload else bool(t <= 0.3 and (t_fem is None or t_fem / t >= 5)),
                notes=(
                    "9.8 N tip load: the postures near the contracted end fold (no equilibrium) "
                    "and are decided by the gap continuation; "
                    if payload
                    else "self-weight only; "
                )
                + "extension_path(design, 100, cluster=True)"
                + (
                    f"; {failed} postures without an FEM solution (timed until they failed)"
                    if failed
                    else ""
                ),
            )
        )
    return out


def bench_montecarlo(plan: Plan, design) -> list[dict]:
    from mera.deformation import deform_paper
    from mera.analysis.montecarlo import clearance_draws, clearance_monte_carlo

    q1, q2 = design.contracted_posture
    gaps = clearance_draws(design, 0, plan.loop_n)

    def loop():
        for i in range(plan.loop_n):
            deform_paper(design, q1, q2, (0.0, 0.0), {k: v[i] for k, v in gaps.items()})

    t, t_loop = side_by_side(
        lambda: clearance_monte_carlo(design, plan.n, model="paper"),
        loop,
        plan.repeats,
        plan.base_repeats,
    )
    scale = plan.n / plan.loop_n
    return [
        record(
            f"Monte Carlo of per-joint clearance, {plan.n:.0e} draws (clearance_monte_carlo)",
            plan.n,
            t,
            f"per-draw Python loop of deform_paper ({plan.loop_n} draws timed, scaled x{scale:g})",
            t_loop * scale,
            target="(none set)",
            met=None,
            notes="26 gaps per draw, uniform 5-10 um; contracted posture, self-weight; "
            "includes drawing the random numbers",
        )
    ]


def bench_lock(plan: Plan, design) -> list[dict]:
    """Issue 21: the chance of a lock (every draw followed to its lock scale), one set of
    sensitivities, one lock-checked fastest motion."""
    from mera.analysis.critical import critical_clearance
    from mera.analysis.montecarlo import clearance_draws, clearance_monte_carlo
    from mera.analysis.motion_lock import lock_free_timing
    from mera.analysis.sensitivity import DESIGN_VALUES, relocate, sensitivities
    from mera.analysis.timing import motion_endpoints
    from mera.deformation.clearance import joint_mapping, frame_gaps
    from mera.dynamics import ScissorDynamics

    q1, q2 = design.contracted_posture
    draws = plan.n // 10  # 1e4 draws in the full run
    alone = 8  # draws located one at a time, scaled

    def batched():
        return clearance_monte_carlo(design, draws, load=(0.0, 0.0), threads=2)

    def one_by_one():
        gaps = clearance_draws(design, 0, alone)
        for i in range(alone):
            pattern = joint_mapping(frame_gaps({k: v[i] for k, v in gaps.items()}, design.n), 8)
            critical_clearance(design, q1, q2, (0.0, 0.0), pattern=pattern)

    start = time.perf_counter()
    mc = batched()
    t_mc = time.perf_counter() - start
    start = time.perf_counter()
    one_by_one()
    t_alone = (time.perf_counter() - start) * draws / alone
    summary = mc.summary()
    rows = [
        record(
            f"chance of a lock: {draws:.0e} draws each followed to its lock scale s* "
            "(clearance_monte_carlo, nonlinear, 5-10 um per pin, self-weight, threads=2)",
            draws,
            t_mc,
            f"each draw's critical clearance alone ({alone} timed, scaled)",
            t_alone,
            target="<= 60 s",
            met=t_mc <= 60,
            notes=f"P(lock) = {summary['lock_probability']['value']:.4g}, s* p50 "
            f"{summary['lock_scale']['p50']:.4g}; first order off by "
            f"{summary['first_order']['relative_error']['median']:.2g} (median)",
        )
    ]
    value = critical_clearance(design, q1, q2, (0.0, 0.0))[0]
    names = [n for n, spec in DESIGN_VALUES.items() if spec.applies(design)]

    def null_vector():
        return sensitivities(design, value)

    def differences():
        """Two new continuations per design value (the check of the null-vector route)."""
        found, _ = sensitivities(design, value, names)
        for name, s in found.items():
            h = 1e-3 * abs(s.value) if s.value else 1e-3 * (1e-3 if s.unit == "kg" else 1e-6)
            relocate(design, value, name, s.value + h)
            relocate(design, value, name, max(s.value - h, 0.0))

    t_s, t_fd = side_by_side(null_vector, differences, plan.repeats, 1)
    rows.append(
        record(
            "sensitivities of the self-weight critical clearance to every design value "
            "(fold null vector)",
            len(null_vector()[0]),
            t_s,
            "central differences of the continuation (two new continuations per value)",
            t_fd,
            target="within 1 % of the differences (tests/test_sensitivity.py)",
            met=None,
        )
    )
    dyn = ScissorDynamics.of(design, 0.0, (0.0, 0.0))
    start_q, end_q = motion_endpoints(design, "extend")
    start = time.perf_counter()
    timing = lock_free_timing(dyn, start_q, end_q, (0.0, 0.0))
    t_dyn = time.perf_counter() - start
    rows.append(
        record(
            "lock-checked fastest extension, self-weight, 10 um (lock_free_timing: toppra, "
            "the lock at 11 stations, every step checked)",
            1,
            t_dyn,
            None,
            None,
            target="(none set)",
            met=None,
            notes=f"{timing.motion.duration:.4f} s never locking against "
            f"{timing.motors_only.duration:.4f} s within the motors alone, which locks",
        )
    )
    return rows


def bench_dynamics(plan: Plan, design) -> list[dict]:
    """Inverse dynamics (M qdd + h + G) of random states, 1 kg payload."""
    from mera.dynamics import ScissorDynamics

    dyn = ScissorDynamics.of(design, payload=1.0)
    q1, q2 = postures(plan.n, seed=4)
    rng = np.random.default_rng(5)
    q = np.stack([q1, q2], -1)
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape) * 5

    def loop():
        for i in range(plan.loop_n):
            dyn.inverse_dynamics(q[i], qd[i], qdd[i])

    t, t_loop = side_by_side(
        lambda: dyn.inverse_dynamics(q, qd, qdd), loop, plan.repeats, plan.base_repeats
    )
    scale = plan.n / plan.loop_n
    return [
        record(
            f"scissor inverse dynamics (ScissorDynamics.inverse_dynamics), {plan.n:.0e} states",
            plan.n,
            t,
            f"the same call state by state in a Python loop ({plan.loop_n} timed, "
            f"scaled x{scale:g})",
            t_loop * scale,
            target="<= 0.5 s",
            met=_met(plan, t <= 0.5, True),
            notes="random postures, rates and accelerations; "
            "1 kg payload; frictionless joints (the prototype's)" + _at(plan),
        )
    ]


def bench_critical(plan: Plan, design) -> list[dict]:
    """Critical values by continuation (issue 11): one posture's critical clearance against a
    bisection with the displacement path's gap stepping; the lock boundary; the report."""
    import shutil
    import tempfile

    from mera.analysis.critical import critical_clearance
    from mera.deformation.nonlinear import FrameSolver
    from mera.present.report import build_report
    from mera.analysis.sweeps import lock_boundary

    q1, q2 = np.radians(5.0), np.radians(175.0)
    W = (0.0, -9.8)

    def located():
        return critical_clearance(design, q1, q2, W)[0].critical

    def bisection():
        """The route without continuation: is there an equilibrium at Ga (8 load steps, 128
        gap steps)? bisected to 0.005 um between 0 and 20 um."""
        solver = FrameSolver(design)
        lo, hi = 0.0, 20e-6
        while hi - lo > 5e-9:
            mid = 0.5 * (lo + hi)
            ok = solver._solve_once(
                np.array([q1]), np.array([q2]), np.array([W]), mid, 8, 128
            ).converged[0]
            lo, hi = (mid, hi) if ok else (lo, mid)
        return lo

    t, t_base = side_by_side(located, bisection, plan.repeats, 1)
    rows = [
        record(
            "critical clearance of one posture (5/175 deg, 9.8 N), continuation",
            1,
            t,
            "bisection to 0.005 um on the displacement path (128 gap steps)",
            t_base,
            target="<= 0.5 s",
            met=t <= 0.5,
            notes=f"Ga* = {located() * 1e6:.4f} um, bisection {bisection() * 1e6:.4f} um",
        )
    ]
    angles = np.linspace(150.0, 175.0, 30)
    start = time.perf_counter()
    lock_boundary(design, angles, (0.0, 1.0, 2.0))
    t_map = time.perf_counter() - start
    rows.append(
        record(
            "lock boundary: critical clearance at 30 contracted angles x 3 payloads",
            90,
            t_map,
            None,
            None,
            target="<= 10 s",
            met=t_map <= 10,
            notes="one batch of 90 continuations",
        )
    )
    scratch = Path(tempfile.mkdtemp())
    try:
        start = time.perf_counter()
        build_report(design, scratch / "report")
        t_rep = time.perf_counter() - start
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    rows.append(
        record(
            "mera report on the prototype (1 kg, 10 um), everything included",
            1,
            t_rep,
            None,
            None,
            target="<= 15 s",
            met=t_rep <= 15,
        )
    )
    return rows


def bench_memory(plan: Plan, design) -> list[dict]:
    """Peak traced memory of batch.evaluate for two batch sizes: outputs and inputs grow with
    N, the working memory (peak minus both) must not."""
    from mera.compute.batch import evaluate

    out = []
    for n in plan.memory_n:
        q1, q2 = postures(n, seed=3)
        inputs = q1.nbytes + q2.nbytes
        tracemalloc.start()
        tracemalloc.reset_peak()
        t = time.perf_counter()
        r = evaluate(design, q1, q2, (0.0, -9.8), model="paper", chunk=plan.memory_chunk)
        seconds = time.perf_counter() - t
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        outputs = sum(a.nbytes for a in r.arrays.values())
        rec = record(
            f"memory: batch.evaluate(model='paper', chunk={plan.memory_chunk}), {n:.0e} postures",
            n,
            seconds,
            None,
            None,
            target="working memory independent of N",
            met=None,
            notes=f"tracemalloc peak {peak / 2**20:.0f} MiB = outputs {outputs / 2**20:.0f} MiB "
            f"+ working {(peak - outputs) / 2**20:.0f} MiB (the inputs q1, q2, "
            f"{inputs / 2**20:.0f} MiB, were made before tracing); seconds under "
            "tracemalloc",
        )
        rec["peak_bytes"] = int(peak)
        rec["working_bytes"] = int(peak - outputs)
        out.append(rec)
        del q1, q2, r
    small, large = out
    ratio = large["working_bytes"] / small["working_bytes"]
    large["met"] = bool(ratio < 1.25)
    large["notes"] += f"; working memory {ratio:.2f}x that of {small['n']:.0e} postures"
    return out


def bench_calibration(plan: Plan, design) -> list[dict]:
    """`mera calibrate`'s fit: 30 synthetic measurements, 4 parameters, nonlinear model."""
    from mera.calibration import apply_parameters, calibrate, predict
    from mera.calibration.synthetic import random_postures, synthesize

    rng = np.random.default_rng(15)
    true = apply_parameters(
        design, {"clearance": 13e-6, "youngs_modulus": 65e9, "q1_offset": 0.06, "q2_offset": -0.04}
    )
    data = synthesize(true, *random_postures(true, 30, rng), 1e-4, rng)
    names = ["clearance", "youngs_modulus", "q1_offset", "q2_offset"]
    runs = []

    def fit():
        runs.append(calibrate(design, data, names))

    def one_row_at_a_time():  # one residual evaluation, posture by posture
        for r in range(len(data)):
            predict(design, data.subset([r]))

    t, t_row = side_by_side(fit, one_row_at_a_time, max(plan.repeats // 2, 2), plan.base_repeats)
    evaluations = runs[-1].evaluations
    return [
        record(
            "calibration: 30 measurements, 4 parameters (clearance, E, both zero offsets), "
            "nonlinear model (mera.calibration.calibrate)",
            30,
            t,
            f"the same {evaluations} model evaluations with one model call per row (one evaluation "
            f"timed, x{evaluations})",
            t_row * evaluations,
            target="<= 5 s",
            met=bool(t <= 5.0),
            notes=f"{evaluations} batched model evaluations (fit, central-difference Jacobian for "
            "the intervals, misfit tests); every value inside its 95 % interval: "
            + str(
                all(
                    p.low <= v <= p.high
                    for p, v in zip(runs[-1].parameters, [13e-6, 65e9, 0.06, -0.04], strict=True)
                )
            ),
        ),
    ]


def bench_compensation(plan: Plan, design) -> list[dict]:
    """Compensated IK of random targets under random loads, in one batch."""
    from mera.calibration.compensation import compensated_ik
    from mera.kinematics import forward_kinematics

    n = 200 if plan is FULL else 40
    rng = np.random.default_rng(16)
    delta = np.radians(rng.uniform(25.0, 167.0, n))
    tilt = np.clip(
        np.radians(rng.uniform(40.0, 140.0, n)), delta / 2 + 0.05, np.pi - delta / 2 - 0.05
    )
    target = forward_kinematics(design.total_length, tilt - delta / 2, tilt + delta / 2)
    load = np.stack([rng.uniform(-3, 3, n), -rng.uniform(0, 9.8, n)], axis=-1)
    results = []
    timed = 10

    def batch():
        results.append(compensated_ik(design, target, load))

    def loop():
        for i in range(timed):
            compensated_ik(design, target[i], load[i])

    t, t_loop = side_by_side(batch, loop, max(plan.repeats // 2, 2), plan.base_repeats)
    r = results[-1]
    ok = r.status == "ok"
    per = t / n
    return [
        record(
            "compensated IK (mera.calibration.compensation.compensated_ik), "
            f"{n} random targets and loads, one batch",
            n,
            t,
            f"the same, target by target ({timed} timed, x{n / timed:g})",
            t_loop * n / timed,
            target="<= 50 ms per target",
            met=bool(per <= 0.05),
            notes=f"{per * 1e3:.2f} ms per target; {ok.sum()} of {n} solved, largest residual "
            f"{np.nanmax(r.residual[ok]) * 1e3:.2g} mm; median rigid-IK miss "
            f"{np.nanmedian(r.rigid_error) * 1e3:.3g} mm; {r.iterations} iterations",
        )
    ]


# ---- whole commands, side by side with earlier code (issue 23) ---------------------------------
PIPE_SCENE = (
    Path(__file__).resolve().parents[1] / "src" / "mera" / "examples" / "pipe_inspection.toml"
)
#: The commands the issue timed, as a user runs them (progress off: stderr is not a terminal).
COMMANDS = {
    "sweep": ["sweep", "-d", "iros2019"],
    "report": ["report", "-d", "iros2019", "--out", "{out}"],
    "solutions": ["solutions", "-d", "iros2019"],
    "park": ["arm", "park", "--scene", str(PIPE_SCENE), "--from", "-3", "0", "0"],
    "plan": ["arm", "plan", "--scene", str(PIPE_SCENE)],
}
#: Targets of issue 23 on an idle 2-core machine: seconds, and times faster than main.
COMMAND_TARGETS = {
    "sweep": (5.0, 10.0),
    "report": (5.0, 3.0),
    "solutions": (5.0, None),
    "park": (3.0, 5.0),
    "plan": (2.0, None),
}


def _run_command(src: Path, argv: list[str]) -> float:
    """Wall-clock seconds of ``python -m mera ARGV`` with ``src`` first on the path."""
    import shutil
    import subprocess
    import tempfile

    scratch = Path(tempfile.mkdtemp())
    args = [a.replace("{out}", str(scratch / "report")) for a in argv]
    env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg")
    try:
        t = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "mera", *args],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            cwd=scratch,
        )
        seconds = time.perf_counter() - t
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    if r.returncode != 0:
        raise RuntimeError(f"mera {' '.join(args)} ({src}) failed: {r.stderr.strip()[-300:]}")
    return seconds


def _calibration_seconds() -> float:
    """Seconds of a fixed pure-Python loop: how fast this machine runs at this moment.

    This machine's speed changes by up to 2.5x for minutes at a time (other jobs on the same
    host); the loop, timed before each command, shows in which state each run was."""
    t = time.perf_counter()
    total = 0
    for k in range(2_000_000):
        total += k
    return time.perf_counter() - t


def bench_commands(plan: Plan, baselines: list[tuple[str, Path]], repeats: int | None = None):
    """Each command of :data:`COMMANDS` on this tree and on every baseline tree (``label=DIR``
    of ``--baseline``, a ``src`` directory), alternately (the order reversed every other
    round), ``repeats`` times; the load average before and after each row.

    Figures: the fastest run of each tree (the machine at its own speed: other jobs only ever
    slow a run down) and the median; the speedup is the median of the ratios of runs made one
    after the other (the same state of the machine), which holds in a slow spell too. The
    seconds of a fixed Python loop before each run (:func:`_calibration_seconds`) say how
    fast the machine was."""
    here = Path(__file__).resolve().parents[1] / "src"
    trees = [("this tree", here), *baselines]
    repeats = (1 if plan is QUICK else 5) if repeats is None else max(1, repeats)
    out = []
    for name, argv in COMMANDS.items():
        load_before = os.getloadavg()
        times: dict[str, list[float]] = {label: [] for label, _ in trees}
        calibration: list[float] = []
        for round_ in range(repeats):
            order = trees if round_ % 2 == 0 else trees[::-1]
            for label, src in order:
                calibration.append(_calibration_seconds())
                times[label].append(_run_command(src, argv))
        load_after = os.getloadavg()
        fastest = {label: min(v) for label, v in times.items()}
        median = {label: float(np.median(v)) for label, v in times.items()}
        seconds = fastest["this tree"]
        limit, factor = COMMAND_TARGETS[name]
        against = baselines[-1][0] if baselines else None  # the last baseline: main
        ratio = (
            float(np.median(np.array(times[against]) / np.array(times["this tree"])))
            if against
            else None
        )
        met = seconds <= limit and (factor is None or ratio is None or ratio >= factor)
        notes = "; ".join(
            f"{label} fastest {fastest[label]:.3g} s, median {median[label]:.3g} s"
            for label, _ in trees
        )
        notes += (
            f"; Python loop {min(calibration):.3g}-{max(calibration):.3g} s before the runs "
            f"(the machine's speed); load average {load_before[0]:.2f} before, "
            f"{load_after[0]:.2f} after; {repeats} runs each"
        )
        rec = record(
            f"mera {' '.join(a if a != str(PIPE_SCENE) else 'PIPE' for a in argv)}",
            1,
            seconds,
            against,
            None if against is None else fastest[against],
            target=f"<= {limit:g} s"
            + (f", >= {factor:g}x {against}" if factor and against else ""),
            met=bool(met),
            notes=notes,
        )
        rec["speedup"] = ratio  # the paired ratio, not the ratio of the two fastest runs
        rec["all_fastest"] = fastest
        rec["all_medians"] = median
        rec["all_runs"] = times
        rec["calibration_seconds"] = calibration
        rec["load_average"] = [load_before[0], load_after[0]]
        out.append(rec)
    return out


# ---- main ------------------------------------------------------------------------------------
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="smaller n, fewer repeats")
    parser.add_argument("--json", action="store_true", help="print a JSON list of records")
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="NAME",
        choices=[
            "statics",
            "statics-scale",
            "paper",
            "nonlinear",
            "montecarlo",
            "dynamics",
            "critical",
            "lock",
            "memory",
            "calibration",
            "compensation",
            "commands",
        ],
        help="run only these benchmarks (commands: not in the full run; needs --baseline)",
    )
    parser.add_argument("--no-fem", action="store_true", help="skip the OpenSeesPy baselines")
    parser.add_argument(
        "--baseline",
        nargs="+",
        default=[],
        metavar="LABEL=SRC",
        help="earlier source trees (their src directory) to time the commands on, side by "
        "side (`--only commands`); the last one is the target's reference (main)",
    )
    parser.add_argument(
        "--repeats",
        type=int,
        default=None,
        help="runs of each command on each tree (`--only commands`; default 5, 1 with --quick)",
    )
    args = parser.parse_args(argv)
    plan = QUICK if args.quick else FULL
    design = resolve_design("iros2019")
    fem = not args.no_fem and _fem_available()
    info = machine()
    chosen = args.only or [
        "statics",
        "statics-scale",
        "paper",
        "nonlinear",
        "montecarlo",
        "dynamics",
        "critical",
        "lock",
        "memory",
        "calibration",
        "compensation",
    ]
    baselines = []
    for item in args.baseline:
        label, _, src = item.partition("=")
        if not src:
            parser.error(f"--baseline {item!r}: give LABEL=SRC")
        baselines.append((label, Path(src)))
    runners = {
        "statics": lambda: bench_statics(plan, design, fem),
        "statics-scale": lambda: bench_statics_scale(plan, design),
        "paper": lambda: bench_paper(plan, design),
        "nonlinear": lambda: bench_nonlinear(plan, design, fem),
        "montecarlo": lambda: bench_montecarlo(plan, design),
        "dynamics": lambda: bench_dynamics(plan, design),
        "critical": lambda: bench_critical(plan, design),
        "lock": lambda: bench_lock(plan, design),
        "memory": lambda: bench_memory(plan, design),
        "calibration": lambda: bench_calibration(plan, design),
        "compensation": lambda: bench_compensation(plan, design),
        "commands": lambda: bench_commands(plan, baselines, args.repeats),
    }
    log = sys.stderr if args.json else sys.stdout  # with --json, stdout is the JSON alone
    print(
        f"machine: {info['cores']} cores, {info['cpu']}; python {info['python']}, numpy "
        f"{info['numpy']}; OPENBLAS_CORETYPE={info['OPENBLAS_CORETYPE']}, "
        f"OPENBLAS_L2_SIZE={info['OPENBLAS_L2_SIZE']}; "
        f"{'quick' if args.quick else 'full'} run, FEM baselines {'on' if fem else 'off'}",
        file=log,
        flush=True,
    )
    records = []
    for key in chosen:
        for rec in runners[key]():
            rec["machine"] = info
            records.append(rec)
            print(_line(rec), file=log, flush=True)
    if args.json:
        json.dump(records, sys.stdout, indent=2)
        print()
    return 0


def _line(rec: dict) -> str:
    met = {True: "met", False: "NOT met", None: "-"}[rec["met"]]
    text = f"- {rec['name']}: {rec['seconds']:.4g} s"
    if rec["baseline_seconds"] is not None:
        text += (
            f"; baseline {rec['baseline_seconds']:.4g} s ({rec['baseline']}); "
            f"speedup {rec['speedup']:.3g}x"
        )
    text += f"; target {rec['target']}: {met}"
    if rec["notes"]:
        text += f" [{rec['notes']}]"
    return text


if __name__ == "__main__":
    raise SystemExit(main())
