from fwav_ident.pipeline.driveline import frequency_response
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    frequency_response(list(snakemake.input.params), snakemake.params.results_dir,
                       snakemake.output.points, snakemake.output.summary, snakemake.output.figure,
                       snakemake.config)
