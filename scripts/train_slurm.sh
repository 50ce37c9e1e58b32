#!/usr/bin/env bash
# Data-parallel training on a Slurm cluster: one rank per task, rank 0 on the first node hosting
# the store. Submit with, e.g.:
#   sbatch --nodes=8 --ntasks-per-node=1 --cpus-per-task=32 scripts/train_slurm.sh /shared/HumanML3D /shared/paper.pt
# Every node must see the data directory and the repository at the same path (or each its own copy:
# the ranks compare a fingerprint of the data and refuse to start when it differs). Extra arguments
# go to `flowmotion train`. GLOO_SOCKET_IFNAME picks the interface the nodes share (e.g. ib0, eth0).
#SBATCH --job-name=flowmotion-train
#SBATCH --output=flowmotion-train-%j.log
set -euo pipefail

data=${1:?usage: train_slurm.sh DATA_DIR OUT.pt [flowmotion train options]}
out=${2:?usage: train_slurm.sh DATA_DIR OUT.pt [flowmotion train options]}
shift 2

master_addr=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
master_port=${MASTER_PORT:-29500}
export PYTHONPATH=${PYTHONPATH:-$(cd "$(dirname "$0")/.." && pwd)/python}

# srun starts one copy per task; each reads its rank from SLURM_PROCID.
srun bash -c 'exec python3 -m flowmotion train "$0" --out "$1" --world-size "$SLURM_NTASKS" --rank "$SLURM_PROCID" \
  --master "$2" --threads "${SLURM_CPUS_PER_TASK:-0}" "${@:3}"' \
  "$data" "$out" "$master_addr:$master_port" --preset paper "$@"
