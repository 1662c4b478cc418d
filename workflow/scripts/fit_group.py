from fwav_ident.pipeline.fit import fit_group
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    fit_group(snakemake.params.model, snakemake.wildcards.group, list(snakemake.input.qc),
              list(snakemake.input.tables), snakemake.config, snakemake.output.default,
              dict(zip(snakemake.params.forms, snakemake.output.alternatives, strict=True)))
