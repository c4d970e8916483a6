"""Importing a module from a file path (benchmark scripts, plugin systems' generated kernels)."""
import importlib.util
import sys


def import_file(name, path):
    """The module ``name`` executed from ``path`` and registered in ``sys.modules`` (the one
    there if it is already imported); a module whose execution fails is not left half-imported
    for the next caller."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module
