#!/usr/bin/env bash
# A sweep as a Slurm job array: task K of N runs `harness sweep SPEC --shard K/N` into
# OUT/shard-K-of-N; a job after the array joins the shards with `harness sweep-merge`.
#
#   jid=$(sbatch --parsable --array=1-16 scripts/sweep-slurm.sh scenarios/sweep-noise.toml out/noise)
#   sbatch --dependency=afterok:$jid --wrap \
#       "harness sweep-merge out/noise/shard-*-of-16 --out out/noise/merged"
#
# HARNESS names the harness binary (default: `harness` on the PATH, e.g. from
# `cargo install --path harness`). Each task uses the CPUs Slurm gives it.
#SBATCH --job-name=cyberoctopus-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
set -euo pipefail
if [ $# -ne 2 ]; then
    echo "usage: sbatch --array=1-N $0 SPEC.toml OUT" >&2
    exit 2
fi
spec=$1
out=$2
: "${SLURM_ARRAY_TASK_ID:?run this as a job array (sbatch --array=1-N)}"
n=${SLURM_ARRAY_TASK_COUNT:?}
k=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-1} + 1))
exec "${HARNESS:-harness}" sweep "$spec" --shard "$k/$n" --quiet \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$out/shard-$k-of-$n"
