"""Snakemake wrapper: transport within every matched segment pair of two scans."""

from otmorph.stages.logs import run_logged
from otmorph.stages.transport import solve_pair

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    solve_pair,
    segment_p=snakemake.input.source,
    segment_q=snakemake.input.target,
    match_arrays=snakemake.input.match_arrays,
    match_summary=snakemake.input.match_summary,
    settings=dict(snakemake.params.settings),
    decay_mode=snakemake.params.decay,
    threads=snakemake.threads,
    output_arrays=snakemake.output.arrays,
    output_summary=snakemake.output.summary,
)
