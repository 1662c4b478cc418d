# Flight: steady cruise segments of each flight log -> results/flight/<run_id>.json; the coupled
# vehicle model at the measured conditions -> results/validation/flight/<run_id>.json; figures.
# Logic: fwav_ident.pipeline.flight. Config: config/flight.yaml (section `flight`).

rule flight_analyse:
    input:
        table="results/ingest/flight/{run_id}.parquet",
        qc="results/qc/flight/{run_id}.json",
    output:
        "results/flight/{run_id}.json",
    params:
        flight=config.get("flight", {}),
        vehicle=config.get("vehicle", {}),
    log:
        "logs/flight/analyse/{run_id}.log",
    benchmark:
        "benchmarks/results/flight/{run_id}.analyse.tsv"
    script:
        "../scripts/flight_analyse.py"


# A flown wing without bench logs: GJ_Nm2 calibrated jointly on the first cruise segment(s) of all
# its flight logs -> results/params/wing/<wing>.json (basis flight_calibrated). One rule per wing
# (its output is the bench fit's path, so the two never compete for a file); it reads the segments
# files, the validations read it, and those segments are left out of them (acyclic).
# Logic: fwav_ident.pipeline.flight_wing.
for _flight_wing in FLIGHT_CALIBRATED_WINGS:

    rule:
        name:
            f"flight_calibrate_wing_{_flight_wing}"
        input:
            unpack(flight_calibration_inputs(_flight_wing)),
            configs=["config/vehicle.yaml", "config/flight.yaml"],
        output:
            f"results/params/wing/{_flight_wing}.json",
        params:
            wing=_flight_wing,
            flight=config.get("flight", {}),
            vehicle=config.get("vehicle", {}),
            fit_wing=(config.get("fit") or {}).get("wing") or {},
        log:
            f"logs/flight/calibrate_wing/{_flight_wing}.log",
        benchmark:
            f"benchmarks/results/flight/calibrate_wing_{_flight_wing}.tsv"
        script:
            "../scripts/flight_calibrate_wing.py"


rule flight_validate:
    input:
        unpack(flight_params),
        flight="results/flight/{run_id}.json",
    output:
        json="results/validation/flight/{run_id}.json",
        bands="results/validation/flight_bands/{run_id}.csv",
    params:
        flight=config.get("flight", {}),
        vehicle=config.get("vehicle", {}),
        # the predicted band draws with the propagation's seed and method, and a wing without
        # identification from the fit.wing bounds (docs/flight-validation.md, "Predicted band")
        uncertainty={k: v for k, v in (config.get("uncertainty") or {}).items()
                     if k in ("seed", "method")},
        fit_wing=(config.get("fit") or {}).get("wing") or {},
    log:
        "logs/flight/validate/{run_id}.log",
    benchmark:
        "benchmarks/results/flight/{run_id}.validate.tsv"
    script:
        "../scripts/flight_validate.py"


rule flight_figures:
    input:
        flight="results/flight/{run_id}.json",
        validation="results/validation/flight/{run_id}.json",
    output:
        plunge=report("results/figures/flight/{run_id}/plunge_cycle.png",
                      caption="../report/flight_plunge.rst", category="6 Flight validation",
                      subcategory="{run_id}"),
        lift=report("results/figures/flight/{run_id}/lift.png",
                    caption="../report/flight_lift.rst", category="6 Flight validation",
                    subcategory="{run_id}"),
    log:
        "logs/flight/figures/{run_id}.log",
    script:
        "../scripts/flight_figures.py"
