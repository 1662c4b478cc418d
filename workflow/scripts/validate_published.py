from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.vehicle import published_table

with job_log(snakemake.log[0]):
    i = snakemake.input
    published_table(i.tradespace, i.sweep, i.bending, i.bench, i.cases, snakemake.config,
                    snakemake.output[0], wing_paths=list(i.get("wings", [])),
                    sensitivity_csv=i.get("sensitivity"))
