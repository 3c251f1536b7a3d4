#!/usr/bin/env bash
# Cross-check of liftopt against LIGGGHTS 3.8 (issue 3, item 6 and Speed): the same mill, particles, Hertz-Mindlin
# parameters and time step in both codes; prints net power, kinetic energy, torque vs M g x_cm and speed.
#
#   cross_check.sh run [--stl FILE | --config CONFIG] [--liftopt] [--workdir DIR] [physics options...]
#       one case. --stl: the mill mesh (metres, axis z, lids z = 0 and L). --config: take the mesh from
#       `liftopt geometry CONFIG --stl`. --liftopt: also run `liftopt evaluate CONFIG --json` first, use its
#       timestep_s (unless --dt is given) and print both codes side by side. Physics options (all also env vars,
#       see `lg_cross.py deck -h`): --youngs --poisson --restitution --friction --rolling --wall-* --density
#       --n-big --d-big --n-small --d-small --diameter --length --rpm --dt --dt-safety --skin --spinup-revs
#       --measure-revs --settle-ke --settle-max --seed --case
#   cross_check.sh compare LIGGGHTS_RESULT.json LIFTOPT.json     side by side from existing results
#   cross_check.sh rows RESULT.json...                           the LIGGGHTS table, one row per case
#
# LIGGGHTS runs serially (one core, no MPI). Work files go to ${WORKDIR:-/tmp/liftopt_liggghts/CASE}.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
py="$here/lg_cross.py"
LIGGGHTS="${LIGGGHTS:-liggghts}"
LIFTOPT="${LIFTOPT:-$repo/build/liftopt}"

die() { echo "cross_check: $*" >&2; exit 2; }
now() { date +%s.%N; }

cmd="${1:-}"
[[ -n "$cmd" ]] || { sed -n '2,17p' "$0"; exit 2; }
shift
case "$cmd" in
  compare) exec python3 "$py" compare "$@" ;;
  rows) exec python3 "$py" rows "$@" ;;
  run) ;;
  -h|--help|help) sed -n '2,17p' "$0"; exit 0 ;;
  *) die "unknown command '$cmd' (run, compare, rows)" ;;
esac

stl="" config="" with_liftopt=0 workdir="${WORKDIR:-}" case_name="${CASE:-}" dt_given=0
fwd=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --stl) stl="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --liftopt) with_liftopt=1; shift ;;
    --workdir) workdir="$2"; shift 2 ;;
    --case) case_name="$2"; shift 2 ;;
    --dt) dt_given=1; fwd+=("$1" "$2"); shift 2 ;;
    *) fwd+=("$1"); shift ;;
  esac
done
[[ -n "$case_name" ]] || case_name="$(basename "${config:-${stl:-lab}}" | sed 's/\.[^.]*$//')"
[[ -n "$workdir" ]] || workdir="/tmp/liftopt_liggghts/$case_name"
mkdir -p "$workdir"
command -v "$LIGGGHTS" >/dev/null || die "no LIGGGHTS ('apt-get install -y --no-install-recommends liggghts')"

# liftopt first (if asked), so that LIGGGHTS uses exactly its time step; both runs happen in this one script
if [[ $with_liftopt -eq 1 ]]; then
  [[ -n "$config" ]] || die "--liftopt needs --config"
  [[ -x "$LIFTOPT" ]] || die "liftopt binary '$LIFTOPT' not found (build it, or set LIFTOPT=)"
  echo "== liftopt evaluate $config (1 thread)"
  t0=$(now)
  OMP_NUM_THREADS=1 "$LIFTOPT" evaluate "$config" --json "$workdir/liftopt.json" > "$workdir/liftopt.txt"
  echo "   done in $(python3 -c "print(f'{$(now)-$t0:.1f}')") s"
  if [[ $dt_given -eq 0 ]]; then
    dt=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['timestep_s'])" "$workdir/liftopt.json")
    fwd+=(--dt "$dt")
  fi
fi

if [[ -z "$stl" ]]; then
  [[ -n "$config" ]] || die "give --stl FILE or --config CONFIG"
  [[ -x "$LIFTOPT" ]] || die "liftopt binary '$LIFTOPT' not found; give --stl"
  stl="$workdir/liftopt_mill.stl"
  "$LIFTOPT" geometry "$config" --stl "$stl" > "$workdir/geometry.txt"
fi

echo "== LIGGGHTS case $case_name"
python3 "$py" deck "$workdir" --stl "$stl" --case "$case_name" "${fwd[@]}"
# wall and CPU seconds of the LIGGGHTS process (CPU/wall < 1 means the machine was oversubscribed)
python3 - "$workdir" "$LIGGGHTS" <<'PY' || { tail -20 "$workdir/screen.txt" >&2; die "LIGGGHTS failed (see $workdir/screen.txt)"; }
import os, subprocess, sys, time
wd, exe = sys.argv[1], sys.argv[2]
env = dict(os.environ, OMP_NUM_THREADS="1")
t0 = time.monotonic()
with open(os.path.join(wd, "screen.txt"), "w") as out:
    p = subprocess.Popen([exe, "-in", "in.mill", "-log", "log.liggghts", "-echo", "none", "-nocite"],
                         cwd=wd, stdout=out, stderr=subprocess.STDOUT, env=env)
    _, status, ru = os.wait4(p.pid, 0)
wall = time.monotonic() - t0
open(os.path.join(wd, "wall_seconds"), "w").write(f"{wall:.3f}\n")
open(os.path.join(wd, "cpu_seconds"), "w").write(f"{ru.ru_utime + ru.ru_stime:.3f}\n")
sys.exit(0 if os.waitstatus_to_exitcode(status) == 0 else 1)
PY
python3 "$py" analyse "$workdir"
echo "   result: $workdir/result.json"

if [[ $with_liftopt -eq 1 ]]; then
  echo
  python3 "$py" compare "$workdir/result.json" "$workdir/liftopt.json"
fi
