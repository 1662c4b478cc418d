from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.vehicle import published_sensitivity

with job_log(snakemake.log[0]):
    i = snakemake.input
    published_sensitivity(list(i.tables), i.servo, i.geartrain, i.battery, i.tradespace,
                          snakemake.config, snakemake.output.csv, snakemake.output.figure,
                          wing_paths=list(i.get("wings", [])))
