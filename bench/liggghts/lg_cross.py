#!/usr/bin/env python3
"""LIGGGHTS side of liftopt's cross-check: deck writer, log/series analysis, side-by-side table.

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
import subprocess
import sys
import time
import tomllib

G = 9.81


# ----------------------------------------------------------------------------------------------------------------
# the case: liftopt's own TOML config (same keys, same --set overrides), so both codes read one parameter set
def set_key(cfg, assignment):
    """Apply one `a.b.c=value` override (liftopt's --set syntax); the value is read as TOML, else as a string."""
    if "=" not in assignment:
        sys.exit(f"--set '{assignment}': expected key=value")
    key, raw = assignment.split("=", 1)
    try:
        value = tomllib.loads("v = " + raw)["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    node = cfg
    parts = key.strip().split(".")
    for k in parts[:-1]:
        if isinstance(node, list):
            k = int(k)
            node = node[k]
        else:
            node = node.setdefault(k, {})
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


def load_case(a):
    """The config with --set applied, resolved to the numbers the deck needs (defaults as liftopt's reader)."""
    with open(a.config, "rb") as f:
        cfg = tomllib.load(f)
    for s in a.set:
        set_key(cfg, s)
    mill, lifters, run = cfg.get("mill", {}), cfg.get("lifters", {}), cfg.get("run", {})
    contact, mats = cfg.get("contact", {}), cfg.get("materials", {})
    if contact.get("model", "hertz_mindlin") != "hertz_mindlin":
        sys.exit("config: the LIGGGHTS cross-check runs Hertz-Mindlin; add --set contact.model=hertz_mindlin")
    if mill.get("axial_boundary", "lids") != "lids":
        sys.exit("config: only mills closed by lids are supported (axial_boundary = \"lids\")")

    def material(name):
        if name not in mats:
            sys.exit(f"config: material '{name}' is not defined under [materials]")
        m = mats[name]
        nu = m.get("poisson_ratio")
        E = m.get("youngs_modulus_Pa")
        if E is None and m.get("shear_modulus_Pa") is not None and nu is not None:
            E = 2 * m["shear_modulus_Pa"] * (1 + nu)
        if E is None or nu is None:
            sys.exit(f"config: material '{name}' needs youngs_modulus_Pa (or shear_modulus_Pa) and poisson_ratio")
        return {"name": name, "density": m.get("density_kg_m3", 0.0), "E": E, "nu": nu,
                "e": m.get("restitution", 0.5), "mu": m.get("friction", 0.5),
                "mur": m.get("rolling_friction", 0.0) if contact.get("rolling_friction", True) else 0.0}
    media = []
    for md in cfg.get("media", []):
        if "count" not in md:
            sys.exit(f"config: medium '{md.get('name')}' is given by fill_fraction; give a count")
        media.append({"name": md.get("name", "medium"), "d": md["diameter_m"], "count": int(md["count"]),
                      "mat": material(md["material"])})
    if not media:
        sys.exit("config: no [[media]]")
    D, L = mill["diameter_m"], mill["length_m"]
    if "speed_rpm" in mill:
        rpm = mill["speed_rpm"]
    else:  # Nc = 42.3 / sqrt(D - d), d the largest ball (core/units.hpp)
        rpm = mill["speed_fraction_critical"] * 42.3 / math.sqrt(D - max(m["d"] for m in media))
    shell = material(mill["shell_material"])
    lid = material(mill.get("lid_material", mill["shell_material"]))
    lifter = material(lifters["material"]) if lifters.get("count", 0) and lifters.get("material") else shell
    c = {"D": D, "L": L, "rpm": rpm, "media": media, "walls": {"shell": shell, "lid": lid, "lifter": lifter},
         "spinup_revs": int(math.ceil(run.get("spinup_revolutions", 1))),
         "measure_revs": int(math.ceil(run.get("measured_revolutions", 3))),
         "safety": run.get("timestep_safety_factor", 0.2), "dt": run.get("timestep_s", 0.0),
         "seed": int(run.get("seed", 1)), "settle_max": run.get("settle_max_s", 8.0),
         "lifter_count": lifters.get("count", 0), "lifter_height": lifters.get("height_m", 0.0)}
    # Rayleigh time (seed 003 eq 6) of the smallest one among the media, as liftopt's automatic step
    c["rayleigh_s"] = min(rayleigh_time(m["d"] / 2, m["mat"]["density"], m["mat"]["E"], m["mat"]["nu"])
                          for m in media)
    if a.dt > 0:
        c["dt"] = a.dt
    elif not c["dt"]:
        c["dt"] = c["safety"] * c["rayleigh_s"]
    if a.spinup_revs is not None:
        c["spinup_revs"] = a.spinup_revs
    if a.measure_revs is not None:
        c["measure_revs"] = a.measure_revs
    c["period_s"] = 60.0 / rpm
    c["omega"] = 2 * math.pi / c["period_s"]
    # whole blocks per revolution; one revolution = blocks_per_rev x block steps (within half a block of 60/rpm)
    c["block_steps"] = max(10, 10 * round(c["period_s"] / c["dt"] / a.blocks_per_rev / 10))
    c["blocks_per_rev"] = a.blocks_per_rev
    c["rev_steps"] = c["block_steps"] * a.blocks_per_rev
    n = sum(m["count"] for m in media)
    c["settle_ke"] = a.settle_ke_per_particle * n
    c["settle_min"] = a.settle_min
    # LIGGGHTS' own best: 0.5 x the smallest radius ran ~10 % faster than liftopt's 0.3 (and 0.75 no faster)
    c["skin"] = a.skin if a.skin > 0 else 0.5 * min(m["d"] for m in media) / 2
    c["case"] = a.case
    return c


def rayleigh_time(radius_m, density, youngs, poisson):
    """Rayleigh time pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)) (seed 003 eq 6)."""
    shear = youngs / (2 * (1 + poisson))
    return math.pi * radius_m * math.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


# ----------------------------------------------------------------------------------------------------------------
# initial packing: balls dropped one by one, in a seeded random size order, onto the lowest free site of a grid
def packing(c, clearance):
    R = c["D"] / 2 - clearance - 0.001
    L = c["L"]
    sizes = [(m["d"] / 2, t) for t, m in enumerate(c["media"], 1) for _ in range(m["count"])]
    random.Random(c["seed"]).shuffle(sizes)
    rs = min(r for r, _ in sizes)
    rb = max(r for r, _ in sizes)
    gap = 0.0005
    step = max(0.001, min(0.003, rs / 3))
    rng = random.Random(c["seed"] + 1)
    cand = []
    n_xy = int(2 * R / step)
    for iy in range(n_xy + 1):
        y = -R + rs + iy * step
        for ix in range(n_xy + 1):
            x = -R + rs + ix * step
            if x * x + y * y > (R - rs) ** 2:
                continue
            for iz in range(int(L / step) + 1):
                z = rs + gap + iz * step
                if z <= L - rs - gap:
                    cand.append((y + rng.uniform(-1e-4, 1e-4), x, z))
    cand.sort()
    dead = bytearray(len(cand))
    cell = 2 * rb + gap
    grid = {}
    placed = []
    first = 0

    def key(x, y, z):
        return int(math.floor(x / cell)), int(math.floor(y / cell)), int(math.floor(z / cell))

    def fits(x, y, z, r):
        if x * x + y * y > (R - r) ** 2 or z < r + gap or z > L - r - gap:
            return False
        cx, cy, cz = key(x, y, z)
        for i in (cx - 1, cx, cx + 1):
            for j in (cy - 1, cy, cy + 1):
                for k in (cz - 1, cz, cz + 1):
                    for (px, py, pz, pr, _) in grid.get((i, j, k), ()):
                        if (px - x) ** 2 + (py - y) ** 2 + (pz - z) ** 2 < (pr + r + gap) ** 2:
                            return False
        return True

    for r, t in sizes:
        while first < len(cand) and dead[first]:
            first += 1
        found = -1
        for ci in range(first, len(cand)):
            if dead[ci]:
                continue
            y, x, z = cand[ci]
            if fits(x, y, z, r):
                found = ci
                break
            if r == rs or not fits(x, y, z, rs):
                dead[ci] = 1  # blocked for the smallest ball, hence for every later ball too
        if found < 0:
            sys.exit(f"packing: no room for ball {len(placed) + 1} of {len(sizes)}; mill too full")
        dead[found] = 1
        y, x, z = cand[found]
        placed.append((x, y, z, r, t))
        grid.setdefault(key(x, y, z), []).append((x, y, z, r, t))
    return placed


def write_data(c, path, placed, ntypes):
    pad = 0.01
    Rb = c["D"] / 2 + pad
    with open(path, "w") as f:
        f.write("LIGGGHTS data file written by lg_cross.py (initial packing)\n\n")
        f.write(f"{len(placed)} atoms\n{ntypes} atom types\n\n")
        f.write(f"{-Rb:.6f} {Rb:.6f} xlo xhi\n{-Rb:.6f} {Rb:.6f} ylo yhi\n")
        f.write(f"{-pad:.6f} {c['L'] + pad:.6f} zlo zhi\n\nAtoms\n\n")
        for i, (x, y, z, r, t) in enumerate(placed, 1):
            rho = c["media"][t - 1]["mat"]["density"]
            f.write(f"{i} {t} {2 * r:.9g} {rho:.9g} {x:.9g} {y:.9g} {z:.9g}\n")


def deck_text(c, types, parts):
    """types: material per atom type (media first, then wall parts); parts: [(name, stl path, type)]."""
    nb = c["block_steps"]
    spin = c["spinup_revs"] * c["rev_steps"]
    meas = c["measure_revs"] * c["rev_steps"]
    chunk = c["rev_steps"] // 4
    chunks = 4 * c["measure_revs"]
    settle_chunks = max(1, math.ceil(c["settle_max"] / (nb * c["dt"])))
    min_chunks = max(1, math.ceil(c["settle_min"] / (nb * c["dt"])))
    n = len(types)

    def peratom(k):
        return " ".join(f"{m[k]:.9g}" for m in types)

    def pairmin(k):  # liftopt's rule: a pair's e, mu and mu_r are the smaller of the two materials' values
        return " ".join(f"{min(types[i][k], types[j][k]):.9g}" for i in range(n) for j in range(n))
    meshes = "\n".join(
        f"fix {name} all mesh/surface/stress file {path} type {t} stress on reference_point 0.0 0.0 0.0"
        for name, path, t in parts)
    names = " ".join(name for name, _, _ in parts)
    moves = "\n".join(
        f"fix rot_{name} all move/mesh mesh {name} rotate origin 0.0 0.0 0.0 axis 0.0 0.0 1.0 "
        f"period {c['period_s']:.12g}" for name, _, _ in parts)
    torque_cols = " ".join(f"f_{name}[1] f_{name}[2] f_{name}[6]" for name, _, _ in parts)
    unfix = "\n".join([f"unfix rot_{name}" for name, _, _ in parts] + ["unfix walls"]
                      + [f"unfix {name}" for name, _, _ in parts])
    tz = "+".join(f"f_{name}[6]" for name, _, _ in parts)
    return f"""# LIGGGHTS 3.8 input written by lg_cross.py, case {c['case']}
# mill D={c['D']} m, L={c['L']} m, {c['rpm']:.6g} rpm CCW about +z; gravity -y
# atom types: {", ".join(f"{i + 1}={m['role']}({m['name']})" for i, m in enumerate(types))}
atom_style      granular
atom_modify     map array
boundary        f f f
newton          off
communicate     single vel yes
units           si
read_data       data.fill
neighbor        {c['skin']:.9g} bin
neigh_modify    delay 0

# Hertz-Mindlin: normal hertz (damping from e), tangential spring history + Coulomb, rolling friction cdt
fix m1 all property/global youngsModulus peratomtype {peratom('E')}
fix m2 all property/global poissonsRatio peratomtype {peratom('nu')}
fix m3 all property/global coefficientRestitution peratomtypepair {n} {pairmin('e')}
fix m4 all property/global coefficientFriction peratomtypepair {n} {pairmin('mu')}
fix m5 all property/global coefficientRollingFriction peratomtypepair {n} {pairmin('mur')}
pair_style      gran model hertz tangential history rolling_friction cdt
pair_coeff      * *
timestep        {c['dt']:.9g}
fix gravi all gravity {G} vector 0.0 -1.0 0.0

# walls: one mesh per part; the stress module gives the total force [1-3] and torque [4-6] of the particles
# ON the mesh about the reference point (the origin, on the axis)
{meshes}
fix walls all wall/gran model hertz tangential history rolling_friction cdt mesh n_meshes {len(parts)} meshes {names}
fix integr all nve/sphere

compute ket all ke
compute ker all erotate/sphere
compute cm all com
variable kesum equal c_ket+c_ker
variable msum equal mass(all)
variable st equal step
variable tz equal {tz}
# angular momentum of the charge about +z (orbital + spin, I = 2/5 m r^2): its change over the window closes
# the torque balance T_walls = M g x_cm + dL/dt
compute spin all property/atom omegaz radius
variable lz atom mass*(x*vy-y*vx+0.4*c_spin[2]*c_spin[2]*c_spin[1])
compute lzsum all reduce sum v_lz
thermo_style    custom step atoms c_ket c_ker v_tz c_cm[1] cpu
thermo          {nb}
thermo_modify   lost error norm no

# settling with the mill at rest, in whole blocks, for at least {c['settle_min']:g} s and until KE <
# {c['settle_ke']:.3g} J (liftopt's per-particle threshold), at most {c['settle_max']:g} s
variable i loop {settle_chunks}
label settle
run {nb}
print "SETTLE step ${{st}} ke ${{kesum}}"
if "${{i}} >= {min_chunks} && ${{kesum}} < {c['settle_ke']:.9g}" then "jump SELF settled"
next i
jump SELF settle
label settled
print "SETTLED step ${{st}} ke ${{kesum}} mass ${{msum}}"

# spin the meshes up at once: CCW seen from +z (right-hand rule about +z), period 60/rpm
{moves}
# every-step averages of the wall forces/torques, 10-step averages of KE and centre of mass, per block
fix tq all ave/time 1 {nb} {nb} v_tz {torque_cols} file torque.dat
fix kin all ave/time 10 {nb // 10} {nb} c_ket c_ker c_cm[1] c_cm[2] c_cm[3] file kinetic.dat
fix amom all ave/time {nb} 1 {nb} c_lzsum file angmom.dat
print "PHASE spinup steps {spin}"
run {spin}
# measured revolutions in {chunks} runs of 1/4 revolution: the same trajectory, and the fastest chunk estimates
# the speed on a quiet machine when other jobs share the cores
print "PHASE measure steps {meas}"
shell ./cpumark.sh measure_start
run {chunk}
variable j loop {chunks - 1}
label measure
print "PHASE measure"
run {chunk} pre no
next j
jump SELF measure
shell ./cpumark.sh measure_end
print "DONE"

# overhead probe: the same run without the mesh walls (balls fall freely for one block); its "Other" time per
# step is the part of "Other" that is not the mesh walls (integration, gravity, KE/centre-of-mass sampling)
unfix tq
{unfix}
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
            m = math.sqrt(sum(x * x for x in n)) or 1.0
            f.write(" facet normal {:.7e} {:.7e} {:.7e}\n  outer loop\n".format(*(x / m for x in n)))
            for w in (p, q, r):
                f.write("   vertex {:.10e} {:.10e} {:.10e}\n".format(*w))
            f.write("  endloop\n endfacet\n")
        f.write("endsolid mill\n")


def split_stl(c, tris):
    """Split the mill mesh into lids (in z = 0 or z = L), shell (all vertices on r = D/2) and lifters (the rest).

    Also checks that the mesh is the configured mill and returns the clearance the initial packing keeps from
    the shell: the depth of the innermost non-lid face (a lifter top).
    """
    zs = [w[2] for t in tris for w in t]
    zmin, zmax = min(zs), max(zs)
    R = c["D"] / 2
    for name, got, want in (("zmin", zmin, 0.0), ("zmax", zmax, c["L"])):
        if abs(got - want) > 0.002:
            sys.exit(f"deck: STL {name} = {got:.5f} m but the mill has lids at z = 0 and L = {c['L']} m")
    rmax = max(math.hypot(w[0], w[1]) for t in tris for w in t)
    if abs(rmax - R) > 0.01 * c["D"]:
        print(f"deck: warning: STL outer radius {rmax:.5f} m vs D/2 = {R:.5f} m", file=sys.stderr)
    ztol, rtol = 1e-6 + 1e-6 * c["L"], 5e-5 + 1e-4 * R
    parts = {"shell": [], "lid": [], "lifter": []}
    for t in tris:
        if all(abs(w[2] - zmin) < ztol for w in t) or all(abs(w[2] - zmax) < ztol for w in t):
            parts["lid"].append(t)
        elif all(abs(math.hypot(w[0], w[1]) - R) < rtol for w in t):
            parts["shell"].append(t)
        else:
            parts["lifter"].append(t)

    def seg_axis_distance(p, q):
        dx, dy = q[0] - p[0], q[1] - p[1]
        ll = dx * dx + dy * dy
        s = 0.0 if ll == 0 else max(0.0, min(1.0, -(p[0] * dx + p[1] * dy) / ll))
        return math.hypot(p[0] + s * dx, p[1] + s * dy)
    # every non-lid face is (nearly) parallel to the axis, so its edges bound its distance from the axis
    inner = [seg_axis_distance(t[i], t[(i + 1) % 3]) for t in parts["shell"] + parts["lifter"] for i in range(3)]
    clearance = max(0.0, R - min(inner)) if inner else 0.0
    return parts, clearance


CPUMARK = r"""#!/bin/sh
# cpumark.sh LABEL: append "LABEL utime stime clock_ticks_per_s" of the ancestor liggghts process
p=$PPID
while [ "$p" -gt 1 ]; do
  [ "$(cat /proc/$p/comm)" = liggghts ] && break
  p=$(cut -d' ' -f4 /proc/$p/stat)
done
[ "$p" -gt 1 ] && echo "$1 $(cut -d' ' -f14,15 /proc/$p/stat) $(getconf CLK_TCK)" >> cpu_marks.txt
exit 0
"""


def cmd_deck(a):
    c = load_case(a)
    wd = os.path.abspath(a.workdir)
    os.makedirs(wd, exist_ok=True)
    if not a.stl or not os.path.exists(a.stl):
        sys.exit(f"deck: STL '{a.stl}' not found")
    tris = read_stl(a.stl)
    parts_tris, clearance = split_stl(c, tris)
    types = [dict(m["mat"], role="medium:" + m["name"]) for m in c["media"]]
    parts = []
    for name in ("shell", "lifter", "lid"):
        if parts_tris[name]:
            types.append(dict(c["walls"][name], role=name))
            path = os.path.join(wd, f"{name}.stl")
            write_ascii_stl(path, parts_tris[name])  # LIGGGHTS 3.8 reads ASCII STL
            parts.append((name, path, len(types)))
    if c["lifter_count"] and not parts_tris["lifter"]:
        print(f"deck: warning: the config has {c['lifter_count']} lifters but the STL has none", file=sys.stderr)
    placed = packing(c, clearance)
    write_data(c, os.path.join(wd, "data.fill"), placed, len(types))
    with open(os.path.join(wd, "in.mill"), "w") as f:
        f.write(deck_text(c, types, parts))
    # CPU seconds of the LIGGGHTS process at the marks (utime + stime from /proc, clock ticks), so that the
    # speed can also be given per CPU-second of the measured phase when other jobs share the cores
    mark = os.path.join(wd, "cpumark.sh")
    with open(mark, "w") as f:
        f.write(CPUMARK)
    os.chmod(mark, 0o755)
    try:
        c["load_average"] = os.getloadavg()[0]
    except OSError:
        c["load_average"] = None
    c["stl_triangles"] = {k: len(v) for k, v in parts_tris.items()}
    c["mass_kg"] = sum(4 / 3 * math.pi * r ** 3 * c["media"][t - 1]["mat"]["density"] for (_, _, _, r, t) in placed)
    c["parts"] = [name for name, _, _ in parts]
    c["types"] = types
    with open(os.path.join(wd, "params.json"), "w") as f:
        json.dump(c, f, indent=1)
    print(f"deck: {len(placed)} balls ({c['mass_kg']:.3f} kg), dt = {c['dt']:.4g} s ({c['dt'] / c['rayleigh_s']:.3g} x "
          f"Rayleigh {c['rayleigh_s']:.4g} s), {c['rpm']:.4g} rpm, {c['rev_steps']} steps/rev, "
          f"triangles {c['stl_triangles']}, lifter clearance {clearance * 1000:.1f} mm -> {wd}")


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
    by_phase = {}
    for r in runs:  # a phase of several runs (the measured chunks) adds up
        agg = by_phase.setdefault(r["phase"], {"steps": 0, "loop_s": 0.0, "seconds": {}, "best": 0.0,
                                               "atoms": r["atoms"], "runs": 0})
        agg["steps"] += r["steps"]
        agg["loop_s"] += r["loop_s"]
        agg["runs"] += 1
        if r["loop_s"] > 0:
            agg["best"] = max(agg["best"], r["atoms"] * r["steps"] / r["loop_s"])
        for k, v in r["seconds"].items():
            agg["seconds"][k] = agg["seconds"].get(k, 0.0) + v
    for agg in by_phase.values():
        agg["share"] = {k: 100 * v / agg["loop_s"] for k, v in agg["seconds"].items()} if agg["loop_s"] else {}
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
    part_torque = {name: [] for name in p["parts"]}
    for r in range(nrev):
        t_blk = tq_m[r * bpr:(r + 1) * bpr]
        k_blk = kin_m[r * bpr:(r + 1) * bpr]
        # column 1 = z torque of the particles on all meshes; the walls act on the charge with the opposite torque
        t_walls = -statistics.fmean(row[1] for row in t_blk)
        for i, name in enumerate(p["parts"]):
            part_torque[name].append(-statistics.fmean(row[2 + 3 * i + 2] for row in t_blk))
        xcm = statistics.fmean(row[3] for row in k_blk)
        torque_rev.append(t_walls)
        power_rev.append(omega * t_walls)
        ke_rev.append(statistics.fmean(row[1] + row[2] for row in k_blk))
        xcm_rev.append(xcm)
        gtq_rev.append(M * G * xcm)
    # torque balance of the charge about +z: dL/dt = T_walls - M g x_cm, with L sampled at block ends
    dldt = None
    am_path = os.path.join(wd, "angmom.dat")
    if os.path.exists(am_path):
        am = read_ave(am_path)
        end = skip + nrev * bpr - 1
        if len(am) > end:
            l0 = am[skip - 1][1] if skip > 0 else 0.0  # at rest (settled) when the mill starts
            dldt = (am[end][1] - l0) / (nrev * p["rev_steps"] * p["dt"])
    P, Pse = mean_stderr(power_rev)
    T, Tse = mean_stderr(torque_rev)
    K, Kse = mean_stderr(ke_rev)
    Tg, Tgse = mean_stderr(gtq_rev)
    rot_steps = spin_run["steps"] + meas_run["steps"]
    rot_loop = spin_run["loop_s"] + meas_run["loop_s"]
    atoms = meas_run["atoms"]
    meas_cpu = None
    try:
        marks = {}
        for line in open(os.path.join(wd, "cpu_marks.txt")):
            label, ut, st, tck = line.split()
            marks[label] = (int(ut) + int(st)) / int(tck)
        meas_cpu = marks["measure_end"] - marks["measure_start"]
    except (OSError, ValueError, KeyError):
        pass
    try:
        times = json.load(open(os.path.join(wd, "liggghts.times.json")))
        wall_s, cpu_s = times["wall_seconds"], times["cpu_seconds"]
    except (OSError, ValueError, KeyError):
        wall_s = cpu_s = None
    res = {
        "code": "LIGGGHTS 3.8.0", "case": p["case"], "particles": atoms, "timestep_s": p["dt"],
        "rayleigh_time_s": p["rayleigh_s"], "steps_rotating": rot_steps,
        "steps": sum(r["steps"] for r in runs if r["phase"] != "probe"), "revolutions_measured": nrev,
        "net_power_W": P, "net_power_stderr_W": Pse, "torque_Nm": T, "torque_stderr_Nm": Tse,
        "gravity_torque_Nm": Tg, "gravity_torque_stderr_Nm": Tgse, "angular_momentum_rate_Nm": dldt,
        "balance_torque_Nm": Tg + dldt if dldt is not None else None, "x_cm_m": statistics.fmean(xcm_rev),
        "mass_kg": M, "kinetic_energy_J": K, "kinetic_energy_stderr_J": Kse,
        "particle_steps_per_second": atoms * meas_run["steps"] / meas_run["loop_s"],
        "particle_steps_per_second_best_chunk": meas_run["best"], "measure_chunks": meas_run["runs"],
        "particle_steps_per_second_rotating": atoms * rot_steps / rot_loop,
        # every run of the deck (settling, spin-up, measured window), as liftopt's particle_steps_per_second
        "particle_steps_per_second_whole_run": (atoms * sum(r["steps"] for r in runs if r["phase"] != "probe")
                                                / max(1e-12, sum(r["loop_s"] for r in runs if r["phase"] != "probe"))),
        "loop_seconds_rotating": rot_loop, "wall_seconds": wall_s, "cpu_seconds": cpu_s,
        "cpu_per_wall": cpu_s / wall_s if cpu_s and wall_s else None,
        # under contention the loop (wall) time overstates the cost: per CPU-second of the measured phase
        # (from the /proc marks around it), else scaled by the whole process' CPU/wall ratio
        "particle_steps_per_cpu_second": (atoms * meas_run["steps"] / meas_cpu if meas_cpu else
                                          atoms * meas_run["steps"] / (meas_run["loop_s"] * cpu_s / wall_s)
                                          if cpu_s and wall_s else None),
        "measure_cpu_seconds": meas_cpu,
        "timing_share_percent_measure": meas_run["share"], "mesh_wall_share_percent": wall_share,
        "settle_steps": sum(r["steps"] for r in settle_runs),
        "settle_particle_steps_per_second": (atoms * sum(r["steps"] for r in settle_runs)
                                             / max(1e-12, sum(r["loop_s"] for r in settle_runs))),
        "stl_triangles": p.get("stl_triangles"), "load_average": p.get("load_average"),
        "power_per_rev_W": power_rev, "kinetic_energy_per_rev_J": ke_rev,
        "torque_by_part_Nm": {k: statistics.fmean(v) for k, v in part_torque.items()},
        "rpm": p["rpm"], "skin_m": p["skin"],
    }
    with open(os.path.join(wd, "result.json"), "w") as f:
        json.dump(res, f, indent=1)
    print_row(res, header=a.header)


HEADER = ("case", "balls", "dt_s", "steps", "P_W", "+-", "KE_J", "Mgx_cm_Nm", "T_wall_Nm", "dT%", "dT_L%",
          "p-steps/s", "p-st/cpu-s", "best-1/4rev", "cpu/wall", "wall_s", "other%", "mesh%", "pair%")


def print_row(r, header=True):
    fmt = ("{:<12} {:>5} {:>9} {:>7} {:>8} {:>6} {:>8} {:>9} {:>9} {:>6} {:>6} {:>10} {:>10} {:>11} {:>8} {:>7} "
           "{:>7} {:>6} {:>6}")
    if header:
        print(fmt.format(*HEADER))
    sh = r.get("timing_share_percent_measure", {})
    dT = 100 * (r["torque_Nm"] - r["gravity_torque_Nm"]) / r["gravity_torque_Nm"] if r["gravity_torque_Nm"] else 0
    bal = r.get("balance_torque_Nm")
    dTL = f"{100 * (r['torque_Nm'] - bal) / bal:+.2f}" if bal else "-"
    print(fmt.format(r["case"], r["particles"], f"{r['timestep_s']:.3e}", r["steps"], f"{r['net_power_W']:.3f}",
                     f"{r['net_power_stderr_W']:.3f}", f"{r['kinetic_energy_J']:.4f}",
                     f"{r['gravity_torque_Nm']:.4f}", f"{r['torque_Nm']:.4f}", f"{dT:+.2f}", dTL,
                     f"{r['particle_steps_per_second']:.3e}",
                     f"{r['particle_steps_per_cpu_second']:.3e}" if r.get("particle_steps_per_cpu_second") else "-",
                     f"{r['particle_steps_per_second_best_chunk']:.3e}"
                     if r.get("particle_steps_per_second_best_chunk") else "-",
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
            ("particle-steps/s, measured", "measured_particle_steps_per_second", "particle_steps_per_second", ""),
            ("particle-steps/s, whole run", "particle_steps_per_second", "particle_steps_per_second_whole_run", ""),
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
    # the same phase in both codes: the measured window (LIGGGHTS' loop time of its measuring runs, liftopt's wall
    # time of its window); the whole runs (settling and spin-up included) beside it
    sp = g(lo, "measured_particle_steps_per_second") / g(lg, "particle_steps_per_second")
    sp_all = g(lo, "particle_steps_per_second") / g(lg, "particle_steps_per_second_whole_run")
    print(f"speed ratio liftopt / LIGGGHTS (particle-steps per second, 1 core, measured window): {sp:.2f}x  "
          f"(target >= 20x; whole runs >= 15x); whole runs: {sp_all:.2f}x")
    # each process' CPU/wall ratio (from `lg_cross.py exec`): below ~0.9 the machine was busy during that run
    lo_times = os.path.join(os.path.dirname(os.path.abspath(a.liftopt)), "liftopt.times.json")
    cpw_lg = lg.get("cpu_per_wall")
    cpw_lo = None
    if os.path.exists(lo_times):
        t = json.load(open(lo_times))
        cpw_lo = t["cpu_seconds"] / t["wall_seconds"] if t["wall_seconds"] else None
    if cpw_lg and cpw_lo:
        lg_cpu_rate = g(lg, "particle_steps_per_cpu_second")
        lo_cpu_rate = g(lo, "measured_particle_steps_per_second") / cpw_lo
        print(f"  CPU-s per wall-s: liftopt {cpw_lo:.2f} (whole process), LIGGGHTS {cpw_lg:.2f}; per CPU-second "
              f"liftopt ~{lo_cpu_rate:.4g}, LIGGGHTS {lg_cpu_rate:.4g} (measured window): ratio "
              f"{lo_cpu_rate / lg_cpu_rate:.2f}x" + ("  (machine busy: trust this one)" if min(cpw_lg, cpw_lo) < 0.9
                                                    else ""))
    if g(lg, "particle_steps_per_second_best_chunk") > 0:
        print(f"  against LIGGGHTS' fastest 1/4 revolution ({g(lg, 'particle_steps_per_second_best_chunk'):.4g} "
              f"particle-steps/s): {g(lo, 'measured_particle_steps_per_second') / g(lg, 'particle_steps_per_second_best_chunk'):.2f}x")
    if not cpw_lo and cpw_lg and cpw_lg < 0.9:
        print(f"  note: LIGGGHTS got only {cpw_lg:.2f} CPU-s per wall-s (machine busy)")
    # The limit is on the window's moment balance T_walls = M g x_cm + dL_z/dt where the charge's angular
    # momentum was sampled: M g x_cm alone holds only in a steady state, and a window of a few revolutions of
    # a lifted charge can change L_z by a few per cent of the torque (4 x 8 mm: +2.08 % without, +0.15 % with).
    gt = g(lg, "gravity_torque_Nm")
    dg = rel(g(lg, "torque_Nm"), gt)
    balanced = bool(lg.get("balance_torque_Nm"))
    print(f"LIGGGHTS torque vs M g x_cm: {g(lg, 'torque_Nm'):.4f} vs {gt:.4f} N m ({dg:+.2f} %"
          + (")" if balanced else ", limit 2 %)"))
    if balanced:
        db = rel(g(lg, "torque_Nm"), g(lg, "balance_torque_Nm"))
        print(f"  with the charge's dL/dt over the window ({g(lg, 'angular_momentum_rate_Nm'):+.4f} N m): "
              f"{db:+.2f} %, limit 2 %")
        dg = db
    if not abs(dg) <= 2:
        bad.append("LIGGGHTS torque vs " + ("M g x_cm + dL/dt" if balanced else "gravity torque"))
    if "gravity_torque_Nm" in lo:
        dl = rel(g(lo, "torque_Nm"), g(lo, "gravity_torque_Nm"))
        print(f"liftopt torque vs its M g x_cm: {g(lo, 'torque_Nm'):.4f} vs {g(lo, 'gravity_torque_Nm'):.4f} N m "
              f"({dl:+.2f} %)")
    if bad:
        print("OUTSIDE LIMITS: " + ", ".join(bad))
    return 1 if bad else 0


def cmd_exec(a):
    """Run a command on one thread; write PREFIX.txt (its output) and PREFIX.times.json (wall and CPU seconds)."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.monotonic()
    with open(a.prefix + ".txt", "w") as out:
        proc = subprocess.Popen(a.command, cwd=a.cwd, stdout=out, stderr=subprocess.STDOUT, env=env)
        _, status, ru = os.wait4(proc.pid, 0)
    wall = time.monotonic() - t0
    with open(a.prefix + ".times.json", "w") as f:
        json.dump({"wall_seconds": wall, "cpu_seconds": ru.ru_utime + ru.ru_stime}, f)
    return os.waitstatus_to_exitcode(status)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("deck", help="write the LIGGGHTS deck for a liftopt config")
    d.add_argument("workdir")
    d.add_argument("--config", required=True, help="liftopt TOML config (the same file liftopt evaluates)")
    d.add_argument("--set", action="append", default=os.environ.get("CROSS_SET", "").split(),
                   metavar="KEY=VALUE", help="liftopt-style override, e.g. lifters.count=0 (repeatable; "
                   "env CROSS_SET='k=v k=v' adds more)")
    d.add_argument("--stl", required=True, help="mill mesh, metres, axis z, lids z = 0 and L (liftopt geometry)")
    d.add_argument("--case", default="case", help="label of the table row")
    d.add_argument("--dt", type=float, default=float(os.environ.get("DT", 0) or 0),
                   help="time step, s (default: run.timestep_s, else safety factor x Rayleigh time)")
    d.add_argument("--spinup-revs", type=int, default=None, help="default: run.spinup_revolutions")
    d.add_argument("--measure-revs", type=int, default=None, help="default: run.measured_revolutions")
    d.add_argument("--skin", type=float, default=float(os.environ.get("SKIN", 0) or 0),
                   help="LIGGGHTS neighbour skin, m (default: 0.5 x smallest radius)")
    d.add_argument("--blocks-per-rev", type=int, default=40, help="averaging blocks per revolution")
    d.add_argument("--settle-ke-per-particle", type=float, default=1e-6,
                   help="settled when KE per particle < this, J (liftopt's default)")
    d.add_argument("--settle-min", type=float, default=0.1, help="settle at least this long, s (liftopt's default)")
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
    ex = sub.add_parser("exec", help="run a command, recording its wall and CPU seconds")
    ex.add_argument("prefix")
    ex.add_argument("--cwd", default=None)
    ex.add_argument("command", nargs=argparse.REMAINDER)
    ex.set_defaults(func=cmd_exec)
    a = ap.parse_args()
    if a.cmd == "exec" and a.command[:1] == ["--"]:
        a.command = a.command[1:]
    sys.exit(a.func(a) or 0)


if __name__ == "__main__":
    main()
