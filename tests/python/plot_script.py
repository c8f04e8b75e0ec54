"""scripts/cellfield_plot.py loaded as a module, for the tests of its helpers."""
import importlib.util
import os

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "cellfield_plot.py")


def load_script():
    spec = importlib.util.spec_from_file_location("cellfield_plot", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod
