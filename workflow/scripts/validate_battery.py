from fwav_ident.pipeline.fit import battery_validation
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    battery_validation(list(snakemake.input), snakemake.output[0])
