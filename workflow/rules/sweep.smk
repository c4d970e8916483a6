# The scene files as the workflow resolved them, and the sweep of one chunk as an MPI job.


localrules:
    scene,
    quarantine,


rule scene:
    """The resolved scene (config overrides and what the figures need applied): the grid of
    the scene's atlas for `stickslip merge`; rewritten when the config changes it."""
    output:
        f"{RESULTS}/{{scene}}/scene.yaml",
    conda:
        ENV
    log:
        f"{LOGS}/scene/{{scene}}.log",
    params:
        text=lambda wildcards: PLAN.scenes[wildcards.scene].to_yaml(),
        about=lambda wildcards: PLAN.scene_about(wildcards.scene),
    shell:
        "printf '%s' {params.text:q} > {output} && echo {params.about:q} > {log}"


rule sweep:
    """Chunk K of N of a scene's grid on `tasks` MPI ranks, into a chunk file named by the
    chunk's content key (Scene.chunk_key), so that chunks two scenes share are computed once.

    The job writes the scene it computes from (the producer's resolved scene, without its
    title: a new title must not recompute chunks) beside the chunk and sweeps that: a chunk
    depends on no other job, only on what determines its content. `threads` equals the ranks:
    the local scheduler counts only threads, so a laptop run never starts more ranks than
    --cores."""
    output:
        chunk=f"{RESULTS}/chunks/{{key}}.nc",
        scene=f"{RESULTS}/chunks/{{key}}.yaml",
    conda:
        ENV
    log:
        f"{LOGS}/sweep/{{key}}.log",
    benchmark:
        f"{LOGS}/benchmarks/sweep/{{key}}.tsv"
    message:
        "sweep {params.about} on {resources.tasks} MPI ranks -> {output.chunk}"
    params:
        scene=lambda wildcards: PLAN.sweep_scene_text(wildcards.key),
        chunk=lambda wildcards: PLAN.sweep_chunk(wildcards.key),
        about=lambda wildcards: PLAN.sweep_about(wildcards.key),
    threads: PLAN.ranks
    resources:
        mpi=PLAN.launcher,
        tasks=PLAN.ranks,
    shell:
        "printf '%s' {params.scene:q} > {output.scene} && "
        "{resources.mpi} -n {resources.tasks} stickslip sweep {output.scene} --chunk {params.chunk} "
        "--out {output.chunk} --expect-ranks {resources.tasks} --progress log > {log} 2>&1"


checkpoint quarantine:
    """A chunk file found corrupt when the workflow started, moved aside as KEY.nc.corrupt (kept
    for inspection) before a merge that needs it. A checkpoint: once it has run, the merge's
    chunks are looked at again, and the one now missing is swept again in this run."""
    input:
        chunk=f"{RESULTS}/chunks/{{key}}.nc",
    output:
        f"{RESULTS}/chunks/{{key}}.nc.corrupt",
    log:
        f"{LOGS}/quarantine/{{key}}.log",
    run:
        quarantine(input.chunk, log[0])
