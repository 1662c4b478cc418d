#!/usr/bin/env bash
# The trade space through a real single-node Slurm beside the local run (called by .ci/run when
# FWAV_SLURM=1): start Slurm (setup.sh), install the executor plugin into the project's venv, run
# benchmarks/slurm_tradespace.py; its report goes to benchmarks/results/slurm_tradespace.txt.
set -euo pipefail
cd "$(dirname "$0")/../.."
bash .ci/slurm/setup.sh
.venv/bin/python -m pip install --quiet 'snakemake-executor-plugin-slurm>=1.2'
MPLBACKEND=Agg .venv/bin/python benchmarks/slurm_tradespace.py "$@"
