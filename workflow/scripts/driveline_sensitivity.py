from fwav_ident.pipeline.driveline import sensitivity
from fwav_ident.pipeline.joblog import job_log

with job_log(snakemake.log[0]):
    out = snakemake.output
    motor = list(snakemake.input.motor)
    sensitivity(snakemake.input.params[0], out.gear, out.spring, out.grid, out.summary,
                out.fig_gear, out.fig_spring, out.fig_grid, snakemake.config,
                motor_path=motor[0] if motor else None, fig_losses=out.fig_losses)
