# Ingest: parse, map columns, convert units, validate -> canonical table + QC record per log.


rule ingest:
    input:
        unpack(ingest_inputs),
    output:
        table="results/ingest/{kind}/{run_id}.parquet",
        qc="results/qc/{kind}/{run_id}.json",
    params:
        log_path=ingest_log_path,
        defaults=ingest_defaults,
        limits=config.get("qc", {}),
    log:
        "logs/ingest/{kind}/{run_id}.log",
    script:
        "../scripts/ingest.py"


rule inventory:
    input:
        qc=all_qc(),
    output:
        "results/qc/inventory.tsv",
    params:
        entries=ENTRIES,
    log:
        "logs/qc/inventory.log",
    script:
        "../scripts/inventory.py"


rule qc_summary:
    input:
        "results/qc/inventory.tsv",
    output:
        "results/qc/summary.json",
    params:
        strict=config.get("strict", False),
    log:
        "logs/qc/summary.log",
    script:
        "../scripts/qc_summary.py"
