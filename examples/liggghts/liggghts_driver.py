#!/usr/bin/env python3
"""A LIGGGHTS 3.8 run of one mill design, as an outside evaluator of `liftopt optimize` ([search.evaluator]).

liftopt writes the design request ($LIFTOPT_REQUEST, request.json in the design's work folder) with the design's
settings as `--set` texts ("set") and the config it came from ("config"). This driver
  1. writes the mill's walls with liftopt's own geometry:  liftopt geometry CONFIG --set ... --stl mill.stl
  2. writes the LIGGGHTS deck with bench/liggghts/lg_cross.py (the cross-check's deck writer: the same
     particles, Hertz-Mindlin constants, packing, settling and rotation as there), from the same config and sets
  3. runs `liggghts -in in.mill` in WORK/liggghts/, on one thread
  4. reads its net power and kinetic energy (lg_cross.py analyse: mean and standard error over the measured
     revolutions) and writes the result document ($LIFTOPT_RESULT) with net_power [W] and kinetic_energy [J]
A step that fails gives {"error": "..."} with the last lines of its output (kept in WORK/liggghts/).

Environment: LIFTOPT (the liftopt binary; default build/liftopt of this checkout), LIGGGHTS (default liggghts),
LIGGGHTS_CHORD_TOLERANCE (STL facet accuracy in m, default 2e-4: the coarse mesh, fast), LIGGGHTS_SPINUP_REVS and
LIGGGHTS_MEASURE_REVS (default: the config's run.spinup_revolutions and run.measured_revolutions).
Standard library only (Python 3.11: tomllib).
"""
import json
import math
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
LG_CROSS = os.path.join(REPO, "bench", "liggghts", "lg_cross.py")
PYTHON = sys.executable or "/usr/bin/python3"


class StepFailed(Exception):
    pass


def step(name, argv, log, cwd=None):
    """Run one step, its output to LOG; raise StepFailed with the last lines of it."""
    with open(log, "w") as out:
        status = subprocess.call(argv, stdout=out, stderr=subprocess.STDOUT, cwd=cwd)
    if status != 0:
        with open(log, errors="replace") as f:
            tail = "".join(f.readlines()[-8:]).strip()
        raise StepFailed(f"{name} failed with status {status} ({log}): {tail}")


def finite_or_none(x):
    return x if x is not None and math.isfinite(x) else None


def run(request):
    work = request["work_dir"]
    case = os.path.join(work, "liggghts")
    os.makedirs(case, exist_ok=True)
    config = request["config"]
    # the cross-check's contact law (lg_cross.py runs Hertz-Mindlin with CDT rolling friction) first, the design last
    sets = ["contact.model=hertz_mindlin", "contact.rolling_friction=true"] + list(request["set"])
    set_args = [a for s in sets for a in ("--set", s)]
    liftopt = os.environ.get("LIFTOPT") or os.path.join(REPO, "build", "liftopt")
    liggghts = os.environ.get("LIGGGHTS", "liggghts")
    stl = os.path.join(case, "mill.stl")
    step("liftopt geometry", [liftopt, "geometry", config, *set_args, "--stl", stl,
                              "--chord-tolerance", os.environ.get("LIGGGHTS_CHORD_TOLERANCE", "2e-4")],
         os.path.join(case, "geometry.txt"))
    # the request's seed places the charge (a TOML integer holds 63 bits), so each evaluation is its own realisation
    seed_arg = ["--set", f"run.seed={request['seed'] % 2 ** 63}"]
    deck = [PYTHON, LG_CROSS, "deck", case, "--config", config, *set_args, *seed_arg, "--stl", stl,
            "--case", f"run{request['id']}"]
    for env, opt in (("LIGGGHTS_SPINUP_REVS", "--spinup-revs"), ("LIGGGHTS_MEASURE_REVS", "--measure-revs")):
        if os.environ.get(env):
            deck += [opt, os.environ[env]]
    step("deck", deck, os.path.join(case, "deck.txt"))
    t0 = time.monotonic()
    step("LIGGGHTS", [PYTHON, LG_CROSS, "exec", "--cwd", case, os.path.join(case, "liggghts"), "--",
                      liggghts, "-in", "in.mill", "-log", "log.liggghts", "-echo", "none", "-nocite"],
         os.path.join(case, "exec.txt"))
    liggghts_s = time.monotonic() - t0
    step("analyse", [PYTHON, LG_CROSS, "analyse", case], os.path.join(case, "analyse.txt"))
    with open(os.path.join(case, "result.json")) as f:
        r = json.load(f)
    return {"objectives": {
                "net_power": {"mean": r["net_power_W"], "stderr": finite_or_none(r["net_power_stderr_W"])},
                "kinetic_energy": {"mean": r["kinetic_energy_J"], "stderr": finite_or_none(r["kinetic_energy_stderr_J"])}},
            "extra": {"code": r["code"], "particles": r["particles"], "timestep_s": r["timestep_s"],
                      "revolutions_measured": r["revolutions_measured"], "torque_Nm": r["torque_Nm"],
                      "gravity_torque_Nm": r["gravity_torque_Nm"], "liggghts_wall_s": liggghts_s,
                      "particle_steps_per_second": r["particle_steps_per_second"]}}


def main():
    request_path = os.environ["LIFTOPT_REQUEST"]
    with open(request_path) as f:
        request = json.load(f)
    result_path = os.environ.get("LIFTOPT_RESULT", os.path.join(request["work_dir"], "result.json"))
    try:
        result = run(request)
    except StepFailed as e:
        result = {"error": str(e)}
    tmp = result_path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(result, f, indent=1, allow_nan=False)
    os.replace(tmp, result_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
