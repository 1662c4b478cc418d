from fwav_ident.pipeline.ingest import ingest_log
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    rec = ingest_log(
        snakemake.params.log_path,
        snakemake.wildcards.kind,
        snakemake.wildcards.run_id,
        snakemake.params.defaults,
        snakemake.output.table,
        snakemake.output.qc,
        limits=snakemake.params.limits,
    )
    print(f"{rec['path']}: {rec['status']}")
