# python/examples/notebook.ipynb is a valid notebook whose code cells run (without Jupyter).
import json
import os

import matplotlib

NOTEBOOK = os.path.join(os.path.dirname(__file__), "..", "..", "python", "examples", "notebook.ipynb")


def test_notebook_cells_run():
    matplotlib.use("Agg")
    with open(NOTEBOOK) as f:
        nb = json.load(f)
    assert nb["nbformat"] == 4
    namespace = {}
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            exec(compile("".join(cell["source"]), NOTEBOOK, "exec"), namespace)
    image = namespace["image"]
    assert image.rgba.shape == (360, 640, 4)
    assert (image.rgba[..., :3] < 250).any()  # the fluid is in the picture
    assert namespace["side"].depth.shape == (360, 640)
