from fwav_ident.pipeline.flight import analyse_flight_log
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    analyse_flight_log(snakemake.input.table, snakemake.input.qc, snakemake.params.flight,
                       snakemake.output[0], vehicle_cfg=snakemake.params.vehicle)
