from fwav_ident.pipeline.flight import flight_figures
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    flight_figures(snakemake.input.flight, snakemake.input.validation, snakemake.output.plunge,
                   snakemake.output.lift)
