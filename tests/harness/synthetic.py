"""Large atlases without their cost: the package's own sweep and merge over a grid of any size,
with the point kernel replaced by a cheap function of the parameters (the atlas is real in
every other respect: its scene, variables, attributes and checksums). For the explorer's tests
and benchmark (a 201 x 201 or 1000 x 1000 atlas in seconds).
"""
import copy
from dataclasses import replace

import numpy as np

from stickslip_core.atlas import merge_chunks
from stickslip_core.point import compute_point
from stickslip_core.regimes import REGIMES
from stickslip_core.scene import Scene, example_scene_path, load_scene
from stickslip_core.sweep import run_chunk


def tiny_document():
    """The packaged tiny map's normalized scene document (a copy to edit)."""
    return copy.deepcopy(load_scene(example_scene_path()).document)


def build(doc, out, compute=None):
    """Sweep ``doc`` on this process into ``out`` (chunk, then merge); returns ``out``."""
    scene = Scene(doc)
    chunk = out.with_suffix(".chunk.nc")
    run_chunk(scene, 0, 1, chunk, progress="none", compute=compute)
    merge_chunks([chunk], out)
    chunk.unlink()
    return out


def synthetic_map(out, n=201):
    """An n x n xi2 x gamma atlas whose lambda1 is a smooth pattern of both parameters (chaotic
    where it exceeds 0.02), every other result taken from one short real point."""
    doc = tiny_document()
    doc.update(name=f"synthetic_{n}", needs=["regime", "lambda_max"],
               sweep=[{"param": "xi2", "linspace": [0.8, 1.6, n]}, {"param": "gamma", "logspace": [0.03, 3.0, n]}])
    scene = Scene(doc)
    base = compute_point(scene.system, scene.params, scene.x0,
                         replace(scene.settings, time=5.0, transient=0.0, max_time=5.0))

    def fake(system, params, x0, settings):
        lam = np.sin(7 * params["xi2"]) * np.cos(3 * np.log(params["gamma"])) * 0.05
        regime = "chaotic" if lam > 0.02 else "periodic"
        return replace(base, regime=regime, regime_code=REGIMES.index(regime), exponents=np.array([lam]),
                       exponents_stderr=np.array([1e-4]), period=0 if regime == "chaotic" else 1)
    return build(doc, out, compute=fake)
