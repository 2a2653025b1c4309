"""Where the service's non-Python files are: `static/`, `templates/` and `migrations/`.

The repository keeps them at its top level (next to `app/`, the design card's layout);
the wheel maps them into the package at build time (`app/static`, `app/templates`,
`app/migrations`, pyproject `package-dir`), so an installed service finds them with
`importlib.resources` wherever it runs from. An editable install or a checkout has no
such copy and uses the top-level folders.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Literal

Resource = Literal["static", "templates", "migrations"]


def resource_dir(name: Resource) -> Path:
    """The folder `name`: inside the installed package if there, else the source tree's."""
    packaged = Path(str(resources.files("app").joinpath(name)))
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[1] / name
