from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.propagation import propagation_job

with job_log(snakemake.log[0]):
    propagation_job(snakemake.wildcards.wing, int(snakemake.wildcards.m), snakemake.input.servo,
                    snakemake.input.geartrain, snakemake.input.battery,
                    list(snakemake.input.get("wings", [])), list(snakemake.input.params),
                    snakemake.config, snakemake.output.draws,
                    snakemake.input.table, steps_path=snakemake.input.get("steps"),
                    histories_csv=snakemake.output.histories)
