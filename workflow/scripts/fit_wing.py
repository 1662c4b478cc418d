from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.wing import fit_wing_group

with job_log(snakemake.log[0]):
    fit_wing_group(
        list(snakemake.input.tables),
        list(snakemake.input.qc),
        snakemake.config["vehicle"],
        snakemake.output.joint,
        options=snakemake.params.options,
        per_run_dir=snakemake.params.runs_dir,
        config=snakemake.config,
    )
