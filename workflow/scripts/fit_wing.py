from pathlib import Path

from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.wing import fit_wing_group

runs = list(snakemake.output.runs)
with job_log(snakemake.log[0]):
    fit_wing_group(
        list(snakemake.input.tables),
        list(snakemake.input.qc),
        snakemake.config["vehicle"],
        snakemake.output.joint,
        options=snakemake.params.options,
        per_run_dir=str(Path(runs[0]).parent) if runs else None,
        config=snakemake.config,
    )
