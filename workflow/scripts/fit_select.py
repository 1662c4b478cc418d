from fwav_ident.pipeline.fit import select_group
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    select_group(snakemake.wildcards.model, snakemake.input[0], snakemake.output[0])
