from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.validate import tradespace_invariants

with job_log(snakemake.log[0]):
    tradespace_invariants(list(snakemake.input.cases), snakemake.output[0])
