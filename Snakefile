# fwav-ident: lab logs -> fitted sub-models -> coupled simulation -> validation report.
# Data flow and layers: docs/architecture.md. Run `snakemake` (profile profiles/default).
from snakemake.utils import min_version

min_version("8.0")

# Numerical libraries single-threaded in every job unless the caller chose otherwise: a BLAS/LAPACK
# reduction split over another number of threads can change the last bits of a fit, and results
# must not depend on the machine's core count (docs/architecture.md, determinism). Jobs, local or
# submitted through a cluster executor, inherit these from the environment.
import os as _os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS"):
    _os.environ.setdefault(_var, "1")


configfile: "config/config.yaml"
configfile: "config/vehicle.yaml"
configfile: "config/mission.yaml"
configfile: "config/driveline.yaml"
configfile: "config/flight.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/vehicle_common.smk"
include: "workflow/rules/ingest.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/vehicle.smk"
include: "workflow/rules/driveline.smk"
include: "workflow/rules/flight.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/uncertainty.smk"
include: "workflow/rules/report.smk"


rule all:
    input:
        "results/qc/inventory.tsv",
        "results/qc/summary.json",
        fit_targets(),
        rules.vehicle_all.input,
        rules.driveline_all.input,
        flight_targets(),
        uncertainty_targets(),
        "reports/validation/index.html",
    default_target: True


onsuccess:
    print(summary_line())


onerror:
    print(summary_line())
