from fwav_ident.pipeline.driveline import torque_contributions
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    torque_contributions(snakemake.input.params[0], snakemake.output.csv, snakemake.output.summary,
                         snakemake.output.figure, snakemake.config)
