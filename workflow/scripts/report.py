from pathlib import Path

from fwav_ident.pipeline.joblog import job_log
from fwav_ident.pipeline.report import ReportInputs, build_report, write_inputs_manifest

with job_log(snakemake.log[0]):
    inputs = ReportInputs.from_mapping(dict(snakemake.input.items()))
    build_report(inputs, Path(snakemake.output.html).parent, command=snakemake.params.command,
                 standalone=snakemake.output.standalone, config=snakemake.config)
    write_inputs_manifest(inputs, snakemake.output.manifest)
