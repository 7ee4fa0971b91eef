"""Snakemake wrapper: the animation frames of a sequence."""

from otmorph.stages.logs import run_logged
from otmorph.stages.transport import write_frames

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    write_frames,
    transports=list(snakemake.input.transports),
    scan_arrays=list(snakemake.input.scans),
    times=list(snakemake.params.times),
    frames_per_time_unit=snakemake.params.frames_per_time_unit,
    output_arrays=snakemake.output.arrays,
    output_summary=snakemake.output.summary,
)
