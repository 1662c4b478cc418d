from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.uncertainty import collect_heldout, collect_identifiability

with job_log(snakemake.log[0]):
    if snakemake.rule == "uncertainty_identifiability":
        collect_identifiability(list(snakemake.input), snakemake.output[0])
    else:
        collect_heldout(list(snakemake.input), snakemake.output[0])
