from fwav_ident.pipeline.fit import fit_run
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    fit_run(snakemake.wildcards.model, snakemake.input.qc, snakemake.input.table,
            snakemake.config, snakemake.output[0])
