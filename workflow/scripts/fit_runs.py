from fwav_ident.pipeline.fit import fit_runs
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    fit_runs(snakemake.params.model, list(snakemake.input.qc), list(snakemake.input.tables),
             snakemake.config, list(snakemake.output))
