#!/usr/bin/env python3
"""LIGGGHTS side of liftopt's cross-check (issue 3, item 6): deck writer, log/series analysis, side-by-side table.

Standard library only. Frame as in core/frame.hpp: mill axis = z through the origin, lids at z = 0 and z = L,
gravity -y, mill turning counter-clockwise seen from +z (omega > 0), so the charge sits at x_cm > 0 and the walls
exert +M g x_cm on it in steady state.

Subcommands
  deck     write data.fill (initial non-overlapping packing) and in.mill (LIGGGHTS input) into a work dir
  analyse  read the work dir after LIGGGHTS ran; print one table row; write result.json
  compare  print a LIGGGHTS result.json and a liftopt `evaluate --json` file side by side
"""
import argparse
import json
import math
import os
import random
import re
import statistics
import struct
import sys

G = 9.81


# ----------------------------------------------------------------------------------------------------------------
# parameters
def add_physics_args(ap):
    """Every physical/numerical parameter of the run; defaults = seed-000 lab mill, env vars override defaults."""
    def env(name, default, cast=float):
        v = os.environ.get(name)
        return cast(v) if v not in (None, "") else default

    ap.add_argument("--case", default=env("CASE", "lab", str), help="label of the table row")
    ap.add_argument("--stl", default=env("STL", "", str), help="mill wall mesh, metres, axis z (from liftopt geometry)")
    ap.add_argument("--diameter", type=float, default=env("MILL_D", 0.25), help="mill inner diameter D, m")
    ap.add_argument("--length", type=float, default=env("MILL_L", 0.20), help="effective length L (lid gap), m")
    ap.add_argument("--rpm", type=float, default=env("RPM", 71.0))
    ap.add_argument("--lifter-height", type=float, default=env("LIFTER_H", 0.0),
                    help="largest lifter height, m: the initial packing stays this far inside the shell")
    ap.add_argument("--n-big", type=int, default=env("N_BIG", 90, int))
    ap.add_argument("--d-big", type=float, default=env("D_BIG", 0.025))
    ap.add_argument("--n-small", type=int, default=env("N_SMALL", 500, int))
    ap.add_argument("--d-small", type=float, default=env("D_SMALL", 0.016))
    ap.add_argument("--density", type=float, default=env("DENSITY", 2500.0), help="ball density, kg/m3")
    ap.add_argument("--youngs", type=float, default=env("YOUNGS", 5e7), help="ball Young's modulus, Pa")
    ap.add_argument("--poisson", type=float, default=env("POISSON", 0.25))
    ap.add_argument("--restitution", type=float, default=env("RESTITUTION", 0.5), help="ball-ball e")
    ap.add_argument("--friction", type=float, default=env("FRICTION", 0.5), help="ball-ball sliding mu")
    ap.add_argument("--rolling", type=float, default=env("ROLLING", 0.01), help="ball-ball rolling mu_r (cdt)")
    ap.add_argument("--wall-youngs", type=float, default=env("WALL_YOUNGS", -1.0), help="default: = ball")
    ap.add_argument("--wall-poisson", type=float, default=env("WALL_POISSON", -1.0), help="default: = ball")
    ap.add_argument("--wall-restitution", type=float, default=env("WALL_RESTITUTION", -1.0), help="default: = ball")
    ap.add_argument("--wall-friction", type=float, default=env("WALL_FRICTION", -1.0), help="default: = ball")
    ap.add_argument("--wall-rolling", type=float, default=env("WALL_ROLLING", -1.0), help="default: = ball")
    ap.add_argument("--dt", type=float, default=env("DT", 0.0), help="time step, s (0: safety x Rayleigh time)")
    ap.add_argument("--dt-safety", type=float, default=env("DT_SAFETY", 0.2),
                    help="fraction of the Rayleigh time of the smallest ball (seed 003 eq 6)")
    ap.add_argument("--skin", type=float, default=env("SKIN", 0.004), help="neighbour skin, m")
    ap.add_argument("--spinup-revs", type=int, default=env("SPINUP_REVS", 1, int))
    ap.add_argument("--measure-revs", type=int, default=env("MEASURE_REVS", 3, int))
    ap.add_argument("--blocks-per-rev", type=int, default=env("BLOCKS_PER_REV", 40, int),
                    help="averaging blocks per revolution in the time series")
    ap.add_argument("--settle-ke", type=float, default=env("SETTLE_KE", 1e-4),
                    help="settling ends when total kinetic energy < this, J")
    ap.add_argument("--settle-max", type=float, default=env("SETTLE_MAX", 1.5), help="settling time limit, s")
    ap.add_argument("--seed", type=int, default=env("SEED", 1, int), help="seed of the initial packing order")


def resolved(a):
    """Fill the wall defaults from the ball material and derive the time step."""
    for k in ("youngs", "poisson", "restitution", "friction", "rolling"):
        if getattr(a, "wall_" + k) < 0:
            setattr(a, "wall_" + k, getattr(a, k))
    a.rayleigh_s = rayleigh_time(min(a.d_small, a.d_big) / 2, a.density, a.youngs, a.poisson)
    if a.dt <= 0:
        a.dt = a.dt_safety * a.rayleigh_s
    a.period_s = 60.0 / a.rpm
    a.omega = 2 * math.pi / a.period_s
    # whole blocks per revolution; one revolution = blocks_per_rev * block steps (within half a block of 60/rpm)
    a.block_steps = max(10, 10 * round(a.period_s / a.dt / a.blocks_per_rev / 10))
    a.rev_steps = a.block_steps * a.blocks_per_rev
    return a


def rayleigh_time(radius_m, density, youngs, poisson):
    """Rayleigh time pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)) (seed 003 eq 6)."""
    shear = youngs / (2 * (1 + poisson))
    return math.pi * radius_m * math.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


# ----------------------------------------------------------------------------------------------------------------
# initial packing: balls dropped one by one, in a seeded random size order, onto the lowest free site of a grid
def packing(a):
    R = a.diameter / 2 - a.lifter_height - 0.001
    L = a.length
    rb, rs = a.d_big / 2, a.d_small / 2
    gap = 0.0005
    sizes = [rb] * a.n_big + [rs] * a.n_small
    random.Random(a.seed).shuffle(sizes)
    step = 0.003
    cand = []
    ny = int(2 * R / step)
    nx = int(2 * R / step)
    nz = int(L / step)
    rng = random.Random(a.seed + 1)
    for iy in range(ny + 1):
        y = -R + rs + iy * step
        for ix in range(nx + 1):
            x = -R + rs + ix * step
            if x * x + y * y > (R - rs) ** 2:
                continue
            for iz in range(nz + 1):
                z = rs + gap + iz * step
                if z > L - rs - gap:
                    continue
                cand.append((y + rng.uniform(-1e-4, 1e-4), x, z))
    cand.sort()
    dead = bytearray(len(cand))
    cell = 2 * rb + gap
    grid = {}
    placed = []
    first = 0

    def fits(x, y, z, r):
        if x * x + y * y > (R - r) ** 2 or z < r + gap or z > L - r - gap:
            return False
        cx, cy, cz = int(math.floor(x / cell)), int(math.floor(y / cell)), int(math.floor(z / cell))
        for i in (cx - 1, cx, cx + 1):
            for j in (cy - 1, cy, cy + 1):
                for k in (cz - 1, cz, cz + 1):
                    for (px, py, pz, pr) in grid.get((i, j, k), ()):
                        if (px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2 < (pr + r + gap) ** 2:
                            return False
        return True

    for r in sizes:
        while first < len(cand) and dead[first]:
            first += 1
        ok = False
        for c in range(first, len(cand)):
            if dead[c]:
                continue
            y, x, z = cand[c]
            if fits(x, y, z, r):
                ok = True
                break
            if r == rs or not fits(x, y, z, rs):
                dead[c] = 1  # blocked for the smallest ball, hence for every later ball too
        if not ok:
            sys.exit(f"packing: no room for ball {len(placed) + 1} of {len(sizes)}; mill too full")
        dead[c] = 1
        placed.append((x, y, z, r))
        grid.setdefault((int(math.floor(x / cell)), int(math.floor(y / cell)), int(math.floor(z / cell))),
                        []).append((x, y, z, r))
    return placed


def write_data(a, path, placed):
    pad = 0.01
    Rb = a.diameter / 2 + pad
    with open(path, "w") as f:
        f.write("LIGGGHTS data file written by lg_cross.py (initial packing)\n\n")
        f.write(f"{len(placed)} atoms\n2 atom types\n\n")
        f.write(f"{-Rb:.6f} {Rb:.6f} xlo xhi\n{-Rb:.6f} {Rb:.6f} ylo yhi\n")
        f.write(f"{-pad:.6f} {a.length + pad:.6f} zlo zhi\n\nAtoms\n\n")
        for i, (x, y, z, r) in enumerate(placed, 1):
            f.write(f"{i} 1 {2 * r:.9g} {a.density:.9g} {x:.9g} {y:.9g} {z:.9g}\n")


def deck_text(a, stl_path):
    nb = a.block_steps
    spin = a.spinup_revs * a.rev_steps
    meas = a.measure_revs * a.rev_steps
    settle_chunks = max(1, math.ceil(a.settle_max / (nb * a.dt)))

    def pair(bb, bw):
        return f"{bb:.9g} {bw:.9g} {bw:.9g} {bw:.9g}"
    return f"""# LIGGGHTS 3.8 input written by lg_cross.py, case {a.case}
# mill D={a.diameter} m, L={a.length} m, {a.rpm} rpm CCW about +z; gravity -y; type 1 = balls, type 2 = walls
atom_style      granular
atom_modify     map array
boundary        f f f
newton          off
communicate     single vel yes
units           si
read_data       data.fill
neighbor        {a.skin:.9g} bin
neigh_modify    delay 0

# Hertz-Mindlin: normal hertz (damping from e), tangential spring history + Coulomb, rolling friction cdt
fix m1 all property/global youngsModulus peratomtype {a.youngs:.9g} {a.wall_youngs:.9g}
fix m2 all property/global poissonsRatio peratomtype {a.poisson:.9g} {a.wall_poisson:.9g}
fix m3 all property/global coefficientRestitution peratomtypepair 2 {pair(a.restitution, a.wall_restitution)}
fix m4 all property/global coefficientFriction peratomtypepair 2 {pair(a.friction, a.wall_friction)}
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {pair(a.rolling, a.wall_rolling)}
pair_style      gran model hertz tangential history rolling_friction cdt
pair_coeff      * *
timestep        {a.dt:.9g}
fix gravi all gravity {G} vector 0.0 -1.0 0.0

# walls: one mesh (shell + lifters + lids); stress module gives total force [1-3] and torque [4-6] of the
# particles ON the mesh about the reference point (the origin, on the axis)
fix mill all mesh/surface/stress file {stl_path} type 2 stress on reference_point 0.0 0.0 0.0
fix walls all wall/gran model hertz tangential history rolling_friction cdt mesh n_meshes 1 meshes mill
fix integr all nve/sphere

compute ket all ke
compute ker all erotate/sphere
compute cm all com
variable kesum equal c_ket+c_ker
variable msum equal mass(all)
variable st equal step
thermo_style    custom step atoms c_ket c_ker f_mill[6] c_cm[1] cpu
thermo          {nb}
thermo_modify   lost error norm no

# settling with the mill at rest, in whole blocks, until KE < {a.settle_ke:g} J or {a.settle_max:g} s
variable i loop {settle_chunks}
label settle
run {nb}
print "SETTLE step ${{st}} ke ${{kesum}}"
if "${{kesum}} < {a.settle_ke:.9g}" then "jump SELF settled"
next i
jump SELF settle
label settled
print "SETTLED step ${{st}} ke ${{kesum}} mass ${{msum}}"

# spin the mesh up at once: CCW seen from +z, period 60/rpm
fix rot all move/mesh mesh mill rotate origin 0.0 0.0 0.0 axis 0.0 0.0 1.0 period {a.period_s:.12g}
# every-step averages of the wall force/torque, 10-step averages of KE and centre of mass, per block
fix tq all ave/time 1 {nb} {nb} f_mill[1] f_mill[2] f_mill[3] f_mill[4] f_mill[5] f_mill[6] file torque.dat
fix kin all ave/time 10 {nb // 10} {nb} c_ket c_ker c_cm[1] c_cm[2] c_cm[3] file kinetic.dat
print "PHASE spinup steps {spin}"
run {spin}
print "PHASE measure steps {meas}"
run {meas}
print "DONE"

# overhead probe: the same run without the mesh walls (balls fall freely for one block); its "Other" time per
# step is the part of "Other" that is not the mesh walls (integration, gravity, KE/centre-of-mass sampling)
unfix tq
unfix rot
unfix walls
unfix mill
thermo_style    custom step atoms c_ket c_ker c_cm[1] cpu
print "PHASE probe steps {nb}"
run {nb}
"""


def read_stl(path):
    """Triangles of an ASCII or binary STL as ((x,y,z),(x,y,z),(x,y,z)) tuples."""
    raw = open(path, "rb").read()
    if len(raw) >= 84:
        n = struct.unpack_from("<I", raw, 80)[0]
        if len(raw) == 84 + 50 * n:
            return [tuple(struct.unpack_from("<3f", raw, 84 + 50 * i + 12 + 12 * k) for k in range(3))
                    for i in range(n)]
    verts = [tuple(float(v) for v in line.split()[1:4])
             for line in raw.decode("ascii", "replace").splitlines() if line.strip().startswith("vertex")]
    if not verts or len(verts) % 3:
        sys.exit(f"deck: '{path}' is neither a binary nor an ASCII STL")
    return [tuple(verts[i:i + 3]) for i in range(0, len(verts), 3)]


def write_ascii_stl(path, tris):
    with open(path, "w") as f:
        f.write("solid mill\n")
        for (p, q, r) in tris:
            u = [q[i] - p[i] for i in range(3)]
            v = [r[i] - p[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            m = math.sqrt(sum(c * c for c in n)) or 1.0
            f.write(" facet normal {:.7e} {:.7e} {:.7e}\n  outer loop\n".format(*(c / m for c in n)))
            for w in (p, q, r):
                f.write("   vertex {:.10e} {:.10e} {:.10e}\n".format(*w))
            f.write("  endloop\n endfacet\n")
        f.write("endsolid mill\n")


def check_stl(a, tris):
    """The mesh must be the mill of the parameters: axis z, lids at z = 0 and L, shell radius D/2.

    Also returns the clearance the initial packing keeps from the shell: the deepest non-lid vertex (a lifter top).
    """
    zs = [w[2] for t in tris for w in t]
    rmax = max(math.hypot(w[0], w[1]) for t in tris for w in t)
    zmin, zmax = min(zs), max(zs)
    tol = 1e-6
    for name, got, want in (("zmin", zmin, 0.0), ("zmax", zmax, a.length)):
        if abs(got - want) > 0.002:
            sys.exit(f"deck: STL {name} = {got:.5f} m but the mill has lids at z = 0 and L = {a.length} m")
    if abs(rmax - a.diameter / 2) > 0.01 * a.diameter:
        print(f"deck: warning: STL outer radius {rmax:.5f} m vs D/2 = {a.diameter / 2:.5f} m", file=sys.stderr)

    def seg_axis_distance(p, q):
        dx, dy = q[0] - p[0], q[1] - p[1]
        ll = dx * dx + dy * dy
        s = 0.0 if ll == 0 else max(0.0, min(1.0, -(p[0] * dx + p[1] * dy) / ll))
        return math.hypot(p[0] + s * dx, p[1] + s * dy)
    # lids excluded; every other face is (nearly) parallel to the axis, so its edges bound its axis distance
    inner = [seg_axis_distance(t[i], t[(i + 1) % 3]) for t in tris
             if not all(abs(w[2] - zmin) < tol for w in t) and not all(abs(w[2] - zmax) < tol for w in t)
             for i in range(3)]
    return max(0.0, a.diameter / 2 - min(inner)) if inner else 0.0


def cmd_deck(a):
    a = resolved(a)
    os.makedirs(a.workdir, exist_ok=True)
    if not a.stl or not os.path.exists(a.stl):
        sys.exit(f"deck: STL '{a.stl}' not found")
    tris = read_stl(a.stl)
    depth = check_stl(a, tris)
    a.lifter_height = max(a.lifter_height, depth)
    a.stl_triangles = len(tris)
    stl_path = os.path.join(os.path.abspath(a.workdir), "mill.stl")
    write_ascii_stl(stl_path, tris)  # LIGGGHTS 3.8 reads ASCII STL
    try:
        a.load_average = os.getloadavg()[0]
    except OSError:
        a.load_average = None
    placed = packing(a)
    write_data(a, os.path.join(a.workdir, "data.fill"), placed)
    with open(os.path.join(a.workdir, "in.mill"), "w") as f:
        f.write(deck_text(a, stl_path))
    params = {k: v for k, v in vars(a).items() if k != "func"}
    params["mass_kg"] = sum(4 / 3 * math.pi * r ** 3 * a.density for (_, _, _, r) in placed)
    with open(os.path.join(a.workdir, "params.json"), "w") as f:
        json.dump(params, f, indent=1)
    print(f"deck: {len(placed)} balls, dt = {a.dt:.4g} s ({a.dt / a.rayleigh_s:.3g} x Rayleigh "
          f"{a.rayleigh_s:.4g} s), {a.rev_steps} steps/rev, block {a.block_steps} steps, "
          f"{a.stl_triangles} triangles, lifter clearance {a.lifter_height * 1000:.1f} mm -> {a.workdir}")


# ----------------------------------------------------------------------------------------------------------------
# analysis
def read_ave(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            rows.append([float(x) for x in line.split()])
    return rows


def parse_log(path):
    """Per `run`: phase (settle/spinup/measure/probe), atoms, steps, loop seconds, timing breakdown (s and %)."""
    runs = []
    cur = None
    phase = "settle"
    with open(path) as f:
        for line in f:
            if line.startswith("PHASE "):
                phase = line.split()[1]
                continue
            m = re.match(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", line)
            if m:
                cur = {"phase": phase, "loop_s": float(m.group(1)), "procs": int(m.group(2)),
                       "steps": int(m.group(3)), "atoms": int(m.group(4)), "share": {}, "seconds": {}}
                runs.append(cur)
                continue
            m = re.match(r"(Pair|Neigh|Comm|Outpt|Output|Modify|Other)\s+time \(%\) = ([\d.eE+-]+) \(([\d.eE+-]+)\)",
                         line)
            if m and cur is not None:
                cur["seconds"][m.group(1)] = float(m.group(2))
                cur["share"][m.group(1)] = float(m.group(3))
                continue
            # newer LAMMPS-style table: "Pair    | min | avg | max | %varavg | %total"
            m = re.match(r"(Pair|Neigh|Comm|Output|Modify|Other)\s*\|.*\|\s*([\d.]+)\s*$", line)
            if m and cur is not None:
                cur["share"][m.group(1)] = float(m.group(2))
    return runs


def mean_stderr(xs):
    m = statistics.fmean(xs)
    se = statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan")
    return m, se


def cmd_analyse(a):
    wd = a.workdir
    p = json.load(open(os.path.join(wd, "params.json")))
    tq = read_ave(os.path.join(wd, "torque.dat"))
    kin = read_ave(os.path.join(wd, "kinetic.dat"))
    runs = parse_log(os.path.join(wd, "log.liggghts"))
    by_phase = {r["phase"]: r for r in runs}
    if "measure" not in by_phase:
        sys.exit("analyse: the LIGGGHTS log has no finished measurement run")
    meas_run = by_phase["measure"]
    spin_run = by_phase.get("spinup", {"steps": 0, "loop_s": 0.0})
    settle_runs = [r for r in runs if r["phase"] == "settle"]
    # share of the measured loop spent in the mesh walls: "Other" (all fixes) minus the wall-free probe's
    # "Other" per step; LIGGGHTS 3.8 books fix wall/gran, fix move/mesh and the mesh neighbour lists there
    wall_share = None
    probe = by_phase.get("probe")
    if probe and "Other" in meas_run["seconds"] and "Other" in probe["seconds"]:
        per_step = meas_run["loop_s"] / meas_run["steps"]
        other = meas_run["seconds"]["Other"] / meas_run["steps"]
        rest = probe["seconds"]["Other"] / probe["steps"]
        wall_share = 100 * (other - rest) / per_step
    nb, bpr = p["block_steps"], p["blocks_per_rev"]
    # the time series start at the first block after the mesh began to turn; drop the spin-up revolutions
    skip = p["spinup_revs"] * bpr
    tq_m, kin_m = tq[skip:], kin[skip:]
    nrev = min(len(tq_m), len(kin_m)) // bpr
    if nrev < 1:
        sys.exit("analyse: no whole measured revolution in the series")
    omega, M = p["omega"], p["mass_kg"]
    torque_rev, power_rev, ke_rev, gtq_rev, xcm_rev = [], [], [], [], []
    for r in range(nrev):
        t_blk = tq_m[r * bpr:(r + 1) * bpr]
        k_blk = kin_m[r * bpr:(r + 1) * bpr]
        # column 6 = z torque of the particles on the mesh; the walls act on the charge with the opposite torque
        t_walls = -statistics.fmean(row[6] for row in t_blk)
        xcm = statistics.fmean(row[3] for row in k_blk)
        torque_rev.append(t_walls)
        power_rev.append(omega * t_walls)
        ke_rev.append(statistics.fmean(row[1] + row[2] for row in k_blk))
        xcm_rev.append(xcm)
        gtq_rev.append(M * G * xcm)
    P, Pse = mean_stderr(power_rev)
    T, Tse = mean_stderr(torque_rev)
    K, Kse = mean_stderr(ke_rev)
    Tg, Tgse = mean_stderr(gtq_rev)
    rot_steps = spin_run["steps"] + meas_run["steps"]
    rot_loop = spin_run["loop_s"] + meas_run["loop_s"]
    atoms = meas_run["atoms"]
    def read_number(name):
        try:
            return float(open(os.path.join(wd, name)).read().strip())
        except (OSError, ValueError):
            return None
    wall_s, cpu_s = read_number("wall_seconds"), read_number("cpu_seconds")
    res = {
        "code": "LIGGGHTS 3.8.0", "case": p["case"], "particles": atoms, "timestep_s": p["dt"],
        "rayleigh_time_s": p["rayleigh_s"], "steps_rotating": rot_steps,
        "steps": sum(r["steps"] for r in runs if r["phase"] != "probe"), "revolutions_measured": nrev,
        "net_power_W": P, "net_power_stderr_W": Pse, "torque_Nm": T, "torque_stderr_Nm": Tse,
        "gravity_torque_Nm": Tg, "gravity_torque_stderr_Nm": Tgse, "x_cm_m": statistics.fmean(xcm_rev),
        "mass_kg": M, "kinetic_energy_J": K, "kinetic_energy_stderr_J": Kse,
        "particle_steps_per_second": atoms * meas_run["steps"] / meas_run["loop_s"],
        "particle_steps_per_second_rotating": atoms * rot_steps / rot_loop,
        "loop_seconds_rotating": rot_loop, "wall_seconds": wall_s, "cpu_seconds": cpu_s,
        "cpu_per_wall": cpu_s / wall_s if cpu_s and wall_s else None,
        # under contention the loop (wall) time overstates the cost; scale it by the process' CPU/wall ratio
        "particle_steps_per_cpu_second": (atoms * meas_run["steps"] / (meas_run["loop_s"] * cpu_s / wall_s)
                                          if cpu_s and wall_s else None),
        "timing_share_percent_measure": meas_run["share"], "mesh_wall_share_percent": wall_share,
        "settle_steps": sum(r["steps"] for r in settle_runs),
        "settle_particle_steps_per_second": (atoms * sum(r["steps"] for r in settle_runs)
                                             / max(1e-12, sum(r["loop_s"] for r in settle_runs))),
        "stl_triangles": p.get("stl_triangles"), "load_average": p.get("load_average"),
        "power_per_rev_W": power_rev, "kinetic_energy_per_rev_J": ke_rev,
    }
    with open(os.path.join(wd, "result.json"), "w") as f:
        json.dump(res, f, indent=1)
    print_row(res, header=a.header)


HEADER = ("case", "balls", "dt_s", "steps", "P_W", "+-", "KE_J", "Mgx_cm_Nm", "T_wall_Nm", "dT%",
          "p-steps/s", "p-st/cpu-s", "cpu/wall", "wall_s", "other%", "mesh%", "pair%")


def print_row(r, header=True):
    fmt = ("{:<12} {:>5} {:>9} {:>7} {:>8} {:>6} {:>8} {:>9} {:>9} {:>6} {:>10} {:>10} {:>8} {:>7} {:>7} {:>6} "
           "{:>6}")
    if header:
        print(fmt.format(*HEADER))
    sh = r.get("timing_share_percent_measure", {})
    dT = 100 * (r["torque_Nm"] - r["gravity_torque_Nm"]) / r["gravity_torque_Nm"] if r["gravity_torque_Nm"] else 0
    print(fmt.format(r["case"], r["particles"], f"{r['timestep_s']:.3e}", r["steps"], f"{r['net_power_W']:.3f}",
                     f"{r['net_power_stderr_W']:.3f}", f"{r['kinetic_energy_J']:.4f}",
                     f"{r['gravity_torque_Nm']:.4f}", f"{r['torque_Nm']:.4f}", f"{dT:+.2f}",
                     f"{r['particle_steps_per_second']:.3e}",
                     f"{r['particle_steps_per_cpu_second']:.3e}" if r.get("particle_steps_per_cpu_second") else "-",
                     f"{r['cpu_per_wall']:.2f}" if r.get("cpu_per_wall") else "-",
                     f"{r['wall_seconds']:.0f}" if r.get("wall_seconds") else "-",
                     f"{sh.get('Other', float('nan')):.1f}",
                     f"{r['mesh_wall_share_percent']:.1f}" if r.get("mesh_wall_share_percent") is not None else "-",
                     f"{sh.get('Pair', float('nan')):.1f}"))


def cmd_row(a):
    for i, path in enumerate(a.results):
        print_row(json.load(open(path)), header=(i == 0))


# ----------------------------------------------------------------------------------------------------------------
# side by side
def cmd_compare(a):
    lg = json.load(open(a.liggghts))
    lo = json.load(open(a.liftopt))

    def g(d, k):
        v = d.get(k)
        return float(v) if isinstance(v, (int, float)) else float("nan")

    def rel(x, y):
        return 100 * (x - y) / y if y not in (0, 0.0) and y == y else float("nan")
    print(f"case {lg.get('case')}: liftopt vs LIGGGHTS (relative difference = (liftopt - LIGGGHTS) / LIGGGHTS)")
    print(f"{'quantity':<28} {'liftopt':>13} {'LIGGGHTS':>13} {'diff %':>8}  limit")
    rows = [("net power W", "net_power_W", "net_power_W", "5 %"),
            ("  stderr W", "net_power_stderr_W", "net_power_stderr_W", ""),
            ("kinetic energy J", "kinetic_energy_J", "kinetic_energy_J", "10 %"),
            ("torque N m", "torque_Nm", "torque_Nm", ""),
            ("time step s", "timestep_s", "timestep_s", "equal"),
            ("particles", "particles", "particles", "equal"),
            ("particle-steps/s (1 core)", "particle_steps_per_second", "particle_steps_per_second", ""),
            ("wall seconds", "wall_seconds", "wall_seconds", "")]
    bad = []
    for name, klo, klg, lim in rows:
        x, y = g(lo, klo), g(lg, klg)
        d = rel(x, y)
        print(f"{name:<28} {x:>13.5g} {y:>13.5g} {d:>+8.2f}  {lim}")
        if lim.endswith("%") and not abs(d) <= float(lim.split()[0]):
            bad.append(name)
    for name, k in (("time step", "timestep_s"), ("particle count", "particles")):
        if not abs(rel(g(lo, k), g(lg, k))) <= 0.1:
            bad.append(name + " differs")
    sp = g(lo, "particle_steps_per_second") / g(lg, "particle_steps_per_second")
    print(f"speed ratio liftopt / LIGGGHTS (particle-steps per second, 1 core): {sp:.2f}x  (target >= 12x)")
    cpw = lg.get("cpu_per_wall")
    if cpw and cpw < 0.9:
        print(f"  note: LIGGGHTS got only {cpw:.2f} CPU-s per wall-s (machine busy); per CPU-second LIGGGHTS did "
              f"{g(lg, 'particle_steps_per_cpu_second'):.4g}, ratio {g(lo, 'particle_steps_per_second') / g(lg, 'particle_steps_per_cpu_second'):.2f}x")
    gt = g(lg, "gravity_torque_Nm")
    dg = rel(g(lg, "torque_Nm"), gt)
    print(f"LIGGGHTS torque vs M g x_cm: {g(lg, 'torque_Nm'):.4f} vs {gt:.4f} N m ({dg:+.2f} %, limit 2 %)")
    if not abs(dg) <= 2:
        bad.append("LIGGGHTS torque vs gravity torque")
    if "gravity_torque_Nm" in lo:
        dl = rel(g(lo, "torque_Nm"), g(lo, "gravity_torque_Nm"))
        print(f"liftopt torque vs its M g x_cm: {g(lo, 'torque_Nm'):.4f} vs {g(lo, 'gravity_torque_Nm'):.4f} N m "
              f"({dl:+.2f} %)")
    if bad:
        print("OUTSIDE LIMITS: " + ", ".join(bad))
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("deck")
    d.add_argument("workdir")
    add_physics_args(d)
    d.set_defaults(func=cmd_deck)
    an = sub.add_parser("analyse")
    an.add_argument("workdir")
    an.add_argument("--no-header", dest="header", action="store_false")
    an.set_defaults(func=cmd_analyse)
    rw = sub.add_parser("rows")
    rw.add_argument("results", nargs="+")
    rw.set_defaults(func=cmd_row)
    c = sub.add_parser("compare")
    c.add_argument("liggghts")
    c.add_argument("liftopt")
    c.set_defaults(func=cmd_compare)
    a = ap.parse_args()
    sys.exit(a.func(a) or 0)


if __name__ == "__main__":
    main()
