#!/bin/bash
# An example batch job: a structure of soilbags on a cluster under Slurm (docs/large_scenes.md).
# NOT RUN ON A CLUSTER: checked on the project's 2-core VM only, where a stand-in srun (Open MPI's
# mpirun with SLURM_NTASKS ranks) ran this script to its end on a small structure.  Adapt the #SBATCH lines, the
# module names and the paths to your site; submit with  sbatch scripts/cluster/soilbag_structure.slurm
#SBATCH --job-name=soilbag-wall
#SBATCH --nodes=1
#SBATCH --ntasks=16               # MPI ranks: about 5000-10000 particles per rank or more (docs/large_scenes.md)
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
#SBATCH --output=%x-%j.out

set -euo pipefail
# the engine and the package: a build of this repository on the cluster (make build, or
# cmake -S . -B build against the site's LIGGGHTS/LAMMPS), here in $SOILBAG
SOILBAG=${SOILBAG:-$HOME/soilbag}
DRIVER=${DRIVER:-$SOILBAG/build/liggghts-soilbag}     # or build/lmp-soilbag (LAMMPS: fix balance)
SCENE=${SCENE:-$SOILBAG/runs/wall}                   # python3 -m soilbag assemble ... --out $SCENE/structure.data
OUT=${OUT:-$SOILBAG/runs/wall_$SLURM_JOB_ID}
# module load openmpi    # the MPI the engine was built with (site-specific)

mkdir -p "$OUT"
cd "$OUT"
# the deck's variables as name=value words (the processor grid: procs_x 0 procs_y 0 leaves it to
# the engine; procs_x 1 cuts only across a tall wall)
DECK_VARS=${DECK_VARS:-"procs_x=0 procs_y=0 tol=1e-3 load=lateral preload=100 fmax=6000"}
vars=()
for nv in $DECK_VARS; do vars+=(-var "${nv%%=*}" "${nv#*=}"); done
srun "$DRIVER" -in "$SOILBAG/decks/soilbag_structure/in.soilbag_structure" \
    -var libdir "$SOILBAG/decks/lib" -var out "$OUT" -var scenedir "$SCENE" "${vars[@]}"
# the report and the figures: a Python 3 with numpy and matplotlib (PYTHON; a module or a venv
# on the cluster; on Debian /usr/bin/python3 with python3-numpy and python3-matplotlib)
PYTHONPATH="$SOILBAG/postproc" MPLBACKEND=Agg "${PYTHON:-python3}" -m soilbag post "$OUT"
