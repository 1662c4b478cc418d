from fwav_ident.pipeline.flight_wing import calibrate_wing_from_flights
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    calibrate_wing_from_flights(snakemake.params.wing, list(snakemake.input.flight),
                                list(snakemake.input.qc), snakemake.input.get("servo"),
                                snakemake.input.get("geartrain"), snakemake.params.flight,
                                snakemake.params.vehicle, snakemake.output[0],
                                fit_wing=snakemake.params.fit_wing, config=snakemake.config)
