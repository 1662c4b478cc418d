from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.uncertainty import check_group

with job_log(snakemake.log[0]):
    check_group(snakemake.wildcards.umodel, snakemake.wildcards.group, list(snakemake.input.qc),
                list(snakemake.input.tables), list(snakemake.input.params), snakemake.config,
                snakemake.output.ident, snakemake.output.heldout)
