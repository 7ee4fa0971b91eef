"""Snakemake wrapper: the browser viewer page of one plant sequence, a time slider."""

from otmorph.stages.logs import run_logged
from otmorph.stages.viewers import write_plant_viewer

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    write_plant_viewer,
    sequence=snakemake.wildcards.sequence,
    transports=list(snakemake.input.transports),
    scan_arrays=list(snakemake.input.scans),
    times=list(snakemake.params.times),
    scan_names=list(snakemake.params.scan_names),
    up_axis=snakemake.params.up_axis,
    max_points=snakemake.params.max_points,
    seed=snakemake.params.seed,
    output_page=snakemake.output.page,
)
