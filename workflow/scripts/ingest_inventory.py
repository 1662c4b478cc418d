from fwav_ident.pipeline.ingest import write_inventory
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    write_inventory(snakemake.params.entries, snakemake.input.qc, ".", snakemake.output[0])
