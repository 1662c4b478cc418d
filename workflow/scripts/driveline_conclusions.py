from fwav_ident.pipeline.driveline import conclusions
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    inp = snakemake.input
    conclusions(inp.extrema, inp.summary, inp.torques, inp.sensitivity, snakemake.output[0],
                snakemake.config)
