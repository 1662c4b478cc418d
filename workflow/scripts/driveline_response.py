from fwav_ident.pipeline.driveline import frequency_response
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    frequency_response(list(snakemake.input.params), list(snakemake.input.qc), list(snakemake.input.tables),
                       snakemake.output.points, snakemake.output.summary, snakemake.output.figure,
                       snakemake.config)
