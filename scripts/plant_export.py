"""Snakemake wrapper: the USD animation of one plant sequence."""

from otmorph.stages.logs import run_logged
from otmorph.stages.plant_export import export_plant_animation

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    export_plant_animation,
    sequence=snakemake.wildcards.sequence,
    transports=list(snakemake.input.transports),
    segment_arrays=list(snakemake.input.segments),
    sequence_summary=snakemake.input.sequence,
    align_summary=snakemake.input.align,
    scan_arrays=list(snakemake.input.scans),
    frames_per_time_unit=snakemake.params.frames_per_time_unit,
    settings=dict(snakemake.params.settings),
    output_usd=snakemake.output.usd,
    output_summary=snakemake.output.summary,
)
