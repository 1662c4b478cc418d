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


rule ingest_inventory:
    input:
        qc=all_qc(),
    output:
        "results/qc/inventory.tsv",
    params:
        entries=ENTRIES,
    log:
        "logs/ingest/inventory.log",
    script:
        "../scripts/ingest_inventory.py"


rule ingest_summary:
    input:
        "results/qc/inventory.tsv",
    output:
        "results/qc/summary.json",
    params:
        strict=config.get("strict", False),
    log:
        "logs/ingest/summary.log",
    script:
        "../scripts/ingest_summary.py"
