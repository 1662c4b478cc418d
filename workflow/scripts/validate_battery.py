from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.validate import battery

with job_log(snakemake.log[0]):
    battery(list(snakemake.input), snakemake.output[0])
