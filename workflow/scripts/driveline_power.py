from fwav_ident.pipeline.driveline import power_efficiency
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    power_efficiency(list(snakemake.input.params), snakemake.output.curves, snakemake.output.extrema,
                     snakemake.output.power, snakemake.output.efficiency, snakemake.config)
