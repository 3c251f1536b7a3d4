#!/usr/bin/env bash
# Installs the Debian packages liftopt needs (only the missing ones), then configures and builds into build/.
# Idempotent and quiet when everything is already there. Usage: ./setup.sh
set -euo pipefail
cd "$(dirname "$0")"

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libnlopt-cxx-dev
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libsundials-dev                      # pulls in MPI and PETSc; accepted (see README)
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libsqlite3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcairo2-dev
  libdxflib-dev                        # reads lifter sections drawn in CAD (DXF)
  libexpat1-dev                        # tests only: reads the VTK (XML) output back
  pybind11-dev python3-dev             # the Python module liftopt (python/), for /usr/bin/python3; optional in CMake
  libopenmpi-dev openmpi-bin           # optional: --executor mpi (mpirun -n K liftopt ...); builds without them too
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup.sh: installing missing Debian packages: ${missing[*]}"
  sudo=""; [[ $(id -u) -ne 0 ]] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

werror=OFF
[[ "${CI:-}" == "true" ]] && werror=ON
if [[ ! -f build/CMakeCache.txt ]]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DLIFTOPT_WERROR=$werror >/dev/null
fi
if ! cmake --build build -j"$(nproc)" >build/build.log 2>&1; then
  tail -n 60 build/build.log >&2
  echo "setup.sh: build failed; full log in build/build.log" >&2
  exit 1
fi
grep -E "warning:" build/build.log | sort -u | head -n 20 >&2 || true
