from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.qc import write_summary

with job_log(snakemake.log[0]):
    write_summary(snakemake.input[0], snakemake.output[0], strict=snakemake.params.strict)
