from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.uncertainty import distribution_table

with job_log(snakemake.log[0]):
    distribution_table(list(snakemake.input), snakemake.config, snakemake.output[0])
