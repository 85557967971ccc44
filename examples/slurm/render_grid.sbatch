#!/bin/bash
# Renders a stimulus grid on a Slurm cluster: one array task per shard, then one merge.
#
#   sbatch --array=1-16 examples/slurm/render_grid.sbatch examples/grids/paper_set.json /scratch/stimuli
#
# Task i of N runs `vagus-render --grid GRID --out OUT --shard i/N`: it renders the items
# whose index mod N is i-1 and writes OUT/manifest-i-of-N.csv. Tasks share nothing but the
# output folder (each item's files are its own), so they may run in any order, on any node,
# and a failed or pre-empted task is simply submitted again (`--array=7`): complete items are
# skipped, a half-written one is rendered again. When every task has succeeded, the last
# step joins the shard manifests into OUT/manifest.csv:
#
#   sbatch --dependency=afterok:<array job id> --wrap "vagus-render --merge-manifests /scratch/stimuli"
#
# or run that command by hand. docs/STIMULI.md explains the grid file and the manifest.
#SBATCH --job-name=vagus-grid
#SBATCH --array=1-16
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=vagus-grid-%A_%a.log
set -euo pipefail

GRID=${1:?usage: sbatch --array=1-N render_grid.sbatch GRID.json OUTDIR}
OUT=${2:?usage: sbatch --array=1-N render_grid.sbatch GRID.json OUTDIR}
# The shard count is the array's size; the array must run 1..N (task ids are shard numbers).
SHARDS=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run as a job array (--array=1-N)}}
SHARD=${SLURM_ARRAY_TASK_ID:?run as a job array (--array=1-N)}
VAGUS_RENDER=${VAGUS_RENDER:-vagus-render}

# Nodes without a GPU render with Mesa llvmpipe; give it the task's cores.
export LP_NUM_THREADS=${LP_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-4}}
# Each node keeps its own Mesa shader cache (the first start compiles the shaders).
export XDG_CACHE_HOME=${XDG_CACHE_HOME:-${TMPDIR:-/tmp}/vagus-cache-$USER}

mkdir -p "$OUT"
echo "vagus-grid: shard $SHARD/$SHARDS of $GRID into $OUT on $(hostname)"
"$VAGUS_RENDER" --grid "$GRID" --out "$OUT" --shard "$SHARD/$SHARDS"
