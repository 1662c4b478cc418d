from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.propagation import collect_attribution

with job_log(snakemake.log[0]):
    collect_attribution(list(snakemake.input), snakemake.output.csv, snakemake.output.figure)
