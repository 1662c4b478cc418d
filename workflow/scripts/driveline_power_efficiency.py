from fwav_ident.pipeline.driveline import power_efficiency
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    out = snakemake.output
    power_efficiency(list(snakemake.input.params), out.curves, out.extrema, out.power,
                     out.efficiency, snakemake.config)
