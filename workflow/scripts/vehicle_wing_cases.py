from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.vehicle import wing_cases

with job_log(snakemake.log[0]):
    wing_cases(snakemake.wildcards.wing, snakemake.input.table, snakemake.input.servo,
               snakemake.input.geartrain, snakemake.input.battery, snakemake.config,
               list(snakemake.output), wing_paths=list(snakemake.input.get("wings", [])))
