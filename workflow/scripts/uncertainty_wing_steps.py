from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.propagation import wing_steps_job

with job_log(snakemake.log[0]):
    wing_steps_job(snakemake.wildcards.wing, snakemake.input.servo, snakemake.input.geartrain,
                   snakemake.input.battery, list(snakemake.input.get("wings", [])),
                   list(snakemake.input.params), snakemake.config, snakemake.output[0])
