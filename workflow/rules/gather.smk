# A scene's chunks merged into its atlas, with the atlas's summary beside it.


rule merge:
    """All chunks of a scene into results/SCENE/atlas.nc (points placed by their parameter
    values, so shared chunks computed for another scene fit), and `stickslip info`'s summary
    (grid, counts per regime, failed points, cost) as results/SCENE/summary.txt."""
    input:
        chunks=scene_chunks,
        scene=f"{RESULTS}/{{scene}}/scene.yaml",
    output:
        atlas=f"{RESULTS}/{{scene}}/atlas.nc",
        summary=f"{RESULTS}/{{scene}}/summary.txt",
    conda:
        ENV
    log:
        f"{LOGS}/merge/{{scene}}.log",
    shell:
        "(stickslip merge {input.chunks} --scene {input.scene} --out {output.atlas} --quiet"
        " && stickslip info {output.atlas} > {output.summary}) > {log} 2>&1"
