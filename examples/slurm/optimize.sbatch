#!/bin/bash
# A liftopt search on 4 nodes: one MPI rank per node, each with all the node's cores for its DEM threads.
# Rank 0 runs the search (surrogate fits, archive, output) and evaluates nothing, so 4 ranks are 3 evaluations
# at a time; ask for one node more than the evaluations you want at once. Submit from the folder that holds the
# config, with liftopt built with MPI (Debian 12: libopenmpi-dev openmpi-bin, then ./setup.sh):
#   sbatch examples/slurm/optimize.sbatch configs/tehran_lab_mill.toml
#SBATCH --job-name=liftopt-optimize
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16          # the DEM threads of each rank's evaluation
#SBATCH --time=12:00:00
#SBATCH --output=liftopt-%j.log
set -euo pipefail

config=${1:?usage: sbatch optimize.sbatch CONFIG.toml [more liftopt optimize options]}
shift
liftopt=${LIFTOPT:-$PWD/build/liftopt}

# Each evaluation runs in a child process forked by its rank; with run.threads = 0 (the default) the DEM takes
# OMP_NUM_THREADS threads, here the cores Slurm gave the rank.
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

# Open MPI's mpirun reads the allocation from Slurm (hosts and slots), so no hostfile is needed.
#   --enable-recovery  a rank that dies (a node failure, the out-of-memory killer) is one failed evaluation and
#                      the search goes on with the others; without it Open MPI ends the whole job
#   --map-by ppr:1:node --bind-to none
#                      one rank per node, free to use all its cores (the default binding would pin each rank,
#                      and the DEM threads of its child, to one core)
#   -x OMP_NUM_THREADS and the liftopt variables: mpirun passes only these to the other nodes' ranks
# With --enable-recovery mpirun exits 0 whatever the ranks exit with: read the log (`liftopt: error:` lines, the
# "N ok, M failed" line) or the archive (`liftopt pareto ARCHIVE`), not mpirun's status.
# LIFTOPT_MPI_TIMEOUT_S: a rank silent this long while it evaluates is given up (default 30 s; a rank sends a
# heartbeat every second, so raise it only for nodes that stall for long).
export LIFTOPT_MPI_TIMEOUT_S=${LIFTOPT_MPI_TIMEOUT_S:-60}
mpirun --enable-recovery --map-by ppr:1:node --bind-to none \
  -x OMP_NUM_THREADS -x LIFTOPT_MPI_TIMEOUT_S \
  "$liftopt" optimize "$config" --executor mpi --archive "${config%.toml}.search.db" --resume "$@"

# srun instead of mpirun works as well with a Slurm built with PMIx (srun --mpi=pmix), but Slurm ends the whole
# step when one task dies unless told otherwise (srun --no-kill --kill-on-bad-exit=0); mpirun --enable-recovery
# is the path tested with Open MPI 4.1.4.
