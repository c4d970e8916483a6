# Figures: each figure of a scene from its atlas, and the paper's point figures.


rule render:
    """One figure of a scene (bifurcation, chaos_map, regime_map, period_map) in every format."""
    input:
        unpack(lambda wildcards: PLAN.render_inputs(wildcards.scene, wildcards.figure)),
    output:
        [f"{RESULTS}/{{scene}}/figures/{{figure}}.{fmt}" for fmt in FORMATS],
    conda:
        ENV
    log:
        f"{LOGS}/render/{{scene}}.{{figure}}.log",
    params:
        options=lambda wildcards: PLAN.render_options(wildcards.scene, wildcards.figure),
        outdir=lambda wildcards: f"{RESULTS}/{wildcards.scene}/figures",
    shell:
        "stickslip render {input.atlas} --out {params.outdir} --figures {wildcards.figure} "
        "{params.options} > {log} 2>&1"


rule compare:
    """Two atlases of one grid compared cell by cell (`stickslip compare`): the disagreement map
    (or, with eps, the eps-convergence map), its data and its counts."""
    input:
        a=lambda wildcards: f"{RESULTS}/{PLAN.comparisons[wildcards.comparison]['a']}/atlas.nc",
        b=lambda wildcards: f"{RESULTS}/{PLAN.comparisons[wildcards.comparison]['b']}/atlas.nc",
    output:
        figures=[f"{RESULTS}/{{comparison}}/{{stem}}.{fmt}" for fmt in FORMATS],
        data=f"{RESULTS}/{{comparison}}/{{stem}}.nc",
        summary=f"{RESULTS}/{{comparison}}/{{stem}}.json",
    wildcard_constraints:
        stem="disagreement|eps_convergence",
    conda:
        ENV
    log:
        f"{LOGS}/compare/{{comparison}}.{{stem}}.log",
    benchmark:
        f"{LOGS}/benchmarks/compare/{{comparison}}.{{stem}}.tsv"
    params:
        eps=lambda wildcards: "--eps" if PLAN.comparisons[wildcards.comparison].get("eps") else "",
        lambda_rtol=lambda wildcards: PLAN.comparisons[wildcards.comparison].get("lambda_rtol", 0.2),
        outdir=lambda wildcards: f"{RESULTS}/{wildcards.comparison}",
        formats=",".join(FORMATS),
    shell:
        "stickslip compare {input.a} {input.b} --out {params.outdir} --name {wildcards.stem} {params.eps} "
        "--lambda-rtol {params.lambda_rtol} --formats {params.formats} --json > {output.summary} 2> {log}"


rule point:
    """One of the paper's point figures: `stickslip point` with all exponents and their
    running history, the JSON result and the point's figures in results/NAME/. Exit 3 (the
    point was computed but did not end well: escaped, out of time) is a result, kept with its
    status in the JSON."""
    output:
        json=f"{RESULTS}/{{point}}/point.json",
        figures=[f"{RESULTS}/{{point}}/{fig}.{fmt}" for fig in plan.POINT_FIGURES for fmt in plan.POINT_FORMATS],
    conda:
        ENV
    log:
        f"{LOGS}/point/{{point}}.log",
    params:
        args=lambda wildcards: PLAN.points[wildcards.point].args,
        outdir=lambda wildcards: f"{RESULTS}/{wildcards.point}",
    shell:
        "stickslip point {params.args} --json --history --plot {params.outdir} > {output.json} 2> {log}"
        " || test $? -eq 3"


onsuccess:
    figures = PLAN.figure_files()
    if figures:
        shown = [f for f in figures if f.endswith(".png")] or figures
        print(f"\nFigures ({len(figures)} files; the PNGs):\n  " + "\n  ".join(shown))
        print(f"Atlases: {RESULTS}/SCENE/atlas.nc (summaries beside them); logs: {LOGS}/")
