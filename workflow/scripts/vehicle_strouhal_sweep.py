from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.vehicle import strouhal_sweep

with job_log(snakemake.log[0]):
    strouhal_sweep(snakemake.input.table, snakemake.input.servo, snakemake.input.geartrain,
                   snakemake.input.battery, snakemake.config, snakemake.output[0],
                   wing_paths=list(snakemake.input.get("wings", [])))
