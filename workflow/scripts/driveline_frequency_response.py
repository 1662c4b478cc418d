from fwav_ident.pipeline.driveline import frequency_response
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    inp, out = snakemake.input, snakemake.output
    frequency_response(list(inp.params), list(inp.qc), list(inp.tables), out.points, out.summary,
                       out.figure, snakemake.config)
