#!/usr/bin/env bash
# The speed and accuracy cross-check against LIGGGHTS 3.8 on the six layouts of the README's table: the lab mill
# as shipped (4 x 6 mm lifters), no lifters, 4 x 4 mm, 4 x 8 mm, 8 x 4 mm and 8 x 8 mm. Each layout is one
# `cross_check.sh run --liftopt` (liftopt, then LIGGGHTS, 1 core each); the six run in two lanes, one pinned to
# each of the first two cores, so that the machine runs exactly two single-threaded jobs at a time.
#
#   six_layouts.sh [PREFIX]          cases PREFIX_lab, PREFIX_L0, ... under /tmp/liftopt_liggghts (PREFIX: x)
#   OLD_LIFTOPT=PATH six_layouts.sh  also runs that liftopt binary (a previous release) on the same layout right
#                                    after the new one, in the same lane, for a paired speed comparison
#
# Prints one row per layout: net power and kinetic energy of both codes and the speed ratios (measured window
# and whole run); with OLD_LIFTOPT also the old binary's window speed and the new/old ratio.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
prefix="${1:-x}"
LIFTOPT="${LIFTOPT:-$repo/build/liftopt}"
config="$repo/configs/tehran_lab_mill.toml"
names=(lab L0 L4x4 L4x8 L8x4 L8x8)
sets=("" "lifters.count=0" "lifters.count=4 lifters.height_m=0.004" "lifters.count=4 lifters.height_m=0.008"
      "lifters.count=8 lifters.height_m=0.004" "lifters.count=8 lifters.height_m=0.008")

run_case() {  # index core
  local i=$1 core=$2 name="${prefix}_${names[$1]}" args=()
  for kv in ${sets[$i]}; do args+=(--set "$kv"); done
  local dir="/tmp/liftopt_liggghts/$name"
  mkdir -p "$dir"
  LIFTOPT="$LIFTOPT" taskset -c "$core" "$here/cross_check.sh" run --liftopt ${args[@]+"${args[@]}"} --case "$name" \
    > "$dir/cross_check.txt" 2>&1 || echo "six_layouts: $name failed (see $dir/cross_check.txt)" >&2
  if [[ -n "${OLD_LIFTOPT:-}" ]]; then
    # the same overrides as cross_check.sh gives the new binary
    taskset -c "$core" python3 "$here/lg_cross.py" exec "$dir/old_liftopt" -- "$OLD_LIFTOPT" evaluate "$config" \
      --set contact.model=hertz_mindlin --set contact.rolling_friction=true ${args[@]+"${args[@]}"} \
      --set run.threads=1 --quiet --json "$dir/old_liftopt.json" || echo "six_layouts: old $name failed" >&2
  fi
}

lane() {  # core indices...
  local core=$1
  shift
  for i in "$@"; do run_case "$i" "$core"; done
}

lane 0 0 2 4 &
lane 1 1 3 5 &
wait

python3 - "$prefix" "${names[@]}" <<'EOF'
import json, os, sys
prefix, names = sys.argv[1], sys.argv[2:]
print(f"{'layout':<8} {'P liftopt':>10} {'P LIGGGHTS':>10} {'dP %':>6} {'KE liftopt':>10} {'KE LIGGGHTS':>11} {'dKE %':>6} "
      f"{'M p-s/s':>8} {'LIGGGHTS':>8} {'window':>7} {'whole':>6} {'old M':>6} {'new/old':>7}")
for n in names:
    d = f"/tmp/liftopt_liggghts/{prefix}_{n}"
    try:
        lo = json.load(open(f"{d}/liftopt.json"))
        lg = json.load(open(f"{d}/result.json"))
    except (OSError, ValueError):
        print(f"{n:<8} (no result)")
        continue
    old = None
    if os.path.exists(f"{d}/old_liftopt.json"):
        old = json.load(open(f"{d}/old_liftopt.json"))
    p, pl = lo["net_power_W"], lg["net_power_W"]
    k, kl = lo["kinetic_energy_J"], lg["kinetic_energy_J"]
    w = lo["measured_particle_steps_per_second"]
    print(f"{n:<8} {p:>10.4f} {pl:>10.4f} {100*(p-pl)/pl:>+6.2f} {k:>10.4f} {kl:>11.4f} {100*(k-kl)/kl:>+6.2f} "
          f"{w/1e6:>8.2f} {lg['particle_steps_per_second']/1e6:>8.3f} {w/lg['particle_steps_per_second']:>6.1f}x "
          f"{lo['particle_steps_per_second']/lg['particle_steps_per_second_whole_run']:>5.1f}x"
          + (f" {old['measured_particle_steps_per_second']/1e6:>6.2f} {w/old['measured_particle_steps_per_second']:>6.2f}x"
             if old else ""))
EOF
