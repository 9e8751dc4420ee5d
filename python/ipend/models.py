# SPDX-License-Identifier: MIT
"""The example model files (examples/models/, described in its README.md) shipped with the
package, so that they work from any folder and from an installed package:

>>> import ipend
>>> ipend.models.names()[:3]
['bogdanov', 'cartpole_gymnasium', 'chain10']
>>> model = ipend.models.load("double")          # the same as ipend.Model.from_file(path)
>>> path = ipend.models.path("quanser_ip02")      # the file itself, e.g. for envs or the CLI
"""

import os as _os

from ._ipend import InvalidArgument as _InvalidArgument

#: The folder the files are in: ipend/model_files/ next to this module (copied there by the
#: build, python/CMakeLists.txt, and by pip, setup.py).
FOLDER = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "model_files")


def names():
    """The example models' names (the file names without .json), sorted; [] if the package was
    built without them."""
    try:
        return sorted(f[:-5] for f in _os.listdir(FOLDER) if f.endswith(".json"))
    except OSError:
        return []


def path(name):
    """The path of the example model `name` ("double" or "double.json"), a str. An unknown name
    raises ipend.InvalidArgument naming it and the known ones.

    Example: ipend.Model.from_file(ipend.models.path("double"))"""
    if not isinstance(name, str):
        raise _InvalidArgument(f"name: expected a str, got {type(name).__name__}")
    stem = name[:-5] if name.endswith(".json") else name
    known = names()
    if stem not in known:
        raise _InvalidArgument(
            f"name: no example model {name!r}; the example models are {', '.join(known) or 'missing from ' + FOLDER}")
    return _os.path.join(FOLDER, stem + ".json")


def load(name):
    """The example model `name` as an ipend.Model (Model.from_file(path(name))).

    Example: ipend.models.load("double").links  # 2"""
    from . import Model

    return Model.from_file(path(name))
