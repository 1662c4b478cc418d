from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.validate import driveline_conclusions

with job_log(snakemake.log[0]):
    inp = snakemake.input
    driveline_conclusions(inp.extrema, inp.summary, inp.torques, inp.sensitivity,
                          snakemake.output[0], snakemake.config)
