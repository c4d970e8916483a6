# Continuation: cycles of a scene's periodic cell continued in its parameter (and in two).


rule continuation:
    """`stickslip continue` from a periodic cell of a scene: the branch (and the doubled ones)
    and its diagram over the scene's brute-force diagram."""
    input:
        unpack(lambda wildcards: PLAN.continuation_inputs(wildcards.name)),
    wildcard_constraints:
        name="|".join(PLAN.continuation_names(two_parameters=False)) or "^$",
    output:
        [f"{RESULTS}/{{name}}/branch.{fmt}" for fmt in FORMATS],
        data=f"{RESULTS}/{{name}}/branch.nc",
        summary=f"{RESULTS}/{{name}}/summary.json",
    conda:
        ENV
    log:
        f"{LOGS}/continuation/{{name}}.log",
    benchmark:
        f"{LOGS}/benchmarks/continuation/{{name}}.tsv"
    params:
        options=lambda wildcards: PLAN.continuation_options(wildcards.name),
        outdir=lambda wildcards: f"{RESULTS}/{wildcards.name}",
        formats=",".join(FORMATS),
    shell:
        "stickslip continue --from {input.atlas} --over {input.atlas} {params.options} --out {params.outdir} "
        "--plot --formats {params.formats} --json > {output.summary} 2> {log}"


rule continuation_two_parameters:
    """As `continuation`, with the folds and period doublings continued in two parameters and
    drawn over a map (curves.*, curve_K.nc)."""
    input:
        unpack(lambda wildcards: PLAN.continuation_inputs(wildcards.name)),
    wildcard_constraints:
        name="|".join(PLAN.continuation_names(two_parameters=True)) or "^$",
    output:
        [f"{RESULTS}/{{name}}/branch.{fmt}" for fmt in FORMATS],
        [f"{RESULTS}/{{name}}/curves.{fmt}" for fmt in FORMATS],
        data=f"{RESULTS}/{{name}}/branch.nc",
        summary=f"{RESULTS}/{{name}}/summary.json",
    conda:
        ENV
    log:
        f"{LOGS}/continuation/{{name}}.log",
    benchmark:
        f"{LOGS}/benchmarks/continuation/{{name}}.tsv"
    params:
        options=lambda wildcards: PLAN.continuation_options(wildcards.name),
        outdir=lambda wildcards: f"{RESULTS}/{wildcards.name}",
        formats=",".join(FORMATS),
    shell:
        "stickslip continue --from {input.atlas} --over {input.atlas} {params.options} --out {params.outdir} "
        "--plot --formats {params.formats} --json > {output.summary} 2> {log}"
