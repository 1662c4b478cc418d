from fwav_ident.pipeline.fit import figures
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    figures(snakemake.wildcards.model, snakemake.input.params, list(snakemake.input.qc),
            list(snakemake.input.tables), snakemake.output[0])
