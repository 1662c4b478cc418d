from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.vehicle import cycle_table

with job_log(snakemake.log[0]):
    cycle_table(snakemake.wildcards.wing, snakemake.input.servo, snakemake.input.geartrain,
                snakemake.input.battery, snakemake.config, snakemake.output[0],
                wing_paths=list(snakemake.input.get("wings", [])))
