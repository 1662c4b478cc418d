from fwav_ident.pipeline.flight import validate_flight_log
from fwav_ident.pipeline.flight_band import band_options
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    validate_flight_log(snakemake.input.flight, snakemake.input.get("servo"),
                        snakemake.input.get("geartrain"), snakemake.params.flight,
                        snakemake.output.json, vehicle_cfg=snakemake.params.vehicle,
                        wing_paths=list(snakemake.input.get("wings", [])),
                        band=band_options(snakemake.params.flight, snakemake.params.uncertainty,
                                          snakemake.params.fit_wing),
                        bands_csv=snakemake.output.bands)
