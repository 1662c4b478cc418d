from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.vehicle import collect

with job_log(snakemake.log[0]):
    collect(snakemake.input.cases, snakemake.output.tradespace, snakemake.output.table2)
