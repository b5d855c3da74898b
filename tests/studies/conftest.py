"""Each study's tests live in the folder of its name; a study deleted from
``src/interrobot/studies`` takes its tests with it (they are not collected)."""

import importlib.util
import os

_HERE = os.path.dirname(__file__)

collect_ignore = [
    name
    for name in sorted(os.listdir(_HERE))
    if os.path.isdir(os.path.join(_HERE, name))
    and not name.startswith("__")
    and importlib.util.find_spec(f"interrobot.studies.{name}") is None
]
