#!/usr/bin/env bash
# The trade space through a real single-node Slurm beside the local run (called by .ci/run when
# FWAV_SLURM=1): start Slurm (setup.sh), install the executor plugin into a venv of its own
# (.venv-slurm), run benchmarks/slurm_tradespace.py; its report goes to
# benchmarks/results/slurm_tradespace.txt.
#
# The plugin never goes into the project's .venv: installed there, every `snakemake` start imports
# it and queries Slurm's configuration (several seconds with no controller), so a local run would
# pay for it. .venv-slurm sees the project's .venv (Snakemake, the package) through a .pth file
# and holds only the plugin and what the plugin needs beyond it; only the Slurm run uses it.
set -euo pipefail
cd "$(dirname "$0")/../.."
SLURM_VENV=${SLURM_VENV:-.venv-slurm}
bash .ci/slurm/setup.sh

# An earlier version of this script installed the plugin into .venv: take it out again.
for dist in snakemake-executor-plugin-slurm snakemake-executor-plugin-slurm-jobstep; do
  if .venv/bin/python -m pip show --quiet "$dist" >/dev/null 2>&1; then
    .venv/bin/python -m pip uninstall --quiet --yes "$dist"
    echo "run.sh: removed $dist from .venv (it belongs in $SLURM_VENV)"
  fi
done

if [ ! -x "$SLURM_VENV/bin/python" ]; then
  "$(.venv/bin/python -c 'import sys; print(sys._base_executable)')" -m venv "$SLURM_VENV"
fi
project_site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
slurm_site=$("$SLURM_VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
# addsitedir (not a bare path line) so that the project venv's own .pth files (the editable
# install of fwav_ident) are read too; the plugin venv's own packages come first on sys.path.
echo "import site; site.addsitedir('$project_site')" > "$slurm_site/zz_fwav_project_venv.pth"
"$SLURM_VENV/bin/python" -m pip install --quiet 'snakemake-executor-plugin-slurm>=1.2'
"$SLURM_VENV/bin/python" -c 'import snakemake, snakemake_executor_plugin_slurm, fwav_ident'
if .venv/bin/python -c 'import snakemake_executor_plugin_slurm' 2>/dev/null; then
  echo "run.sh: snakemake_executor_plugin_slurm is importable from .venv (expected only in $SLURM_VENV)"
  exit 1
fi
MPLBACKEND=Agg .venv/bin/python benchmarks/slurm_tradespace.py \
  --slurm-python "$SLURM_VENV/bin/python" "$@"
