from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.propagation import collect

with job_log(snakemake.log[0]):
    collect(list(snakemake.input.draws), snakemake.config, snakemake.output.csv,
            snakemake.output.optimum, snakemake.output.endurance, snakemake.output.lift,
            tradespace_csv=snakemake.input.tradespace,
            history_csvs=list(snakemake.input.histories), figure_history=snakemake.output.history)
