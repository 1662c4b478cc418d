# Report: results files -> reports/validation/index.html (figures beside it in figures/).
# The report renders, it computes nothing (fwav_ident.pipeline.report). Every results file it
# shows is an input here, so changing one rebuilds the report.

rule report:
    input:
        unpack(report_inputs),
    output:
        html="reports/validation/index.html",
        standalone=report("reports/validation/standalone.html", caption="../report/validation_report.rst",
                          category="0 Validation report"),
        manifest="reports/validation/inputs.json",
    params:
        command="snakemake --cores 2 reports/validation/index.html",
    log:
        "logs/report/report.log",
    benchmark:
        "benchmarks/results/report/report.tsv"
    script:
        "../scripts/report.py"
