from pathlib import Path

from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.vehicle import figures

with job_log(snakemake.log[0]):
    i = snakemake.input
    figures(i.cases, i.tradespace, i.sweep, i.bending, Path(snakemake.output[0]).parent)
