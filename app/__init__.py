"""dbn: a dynamic behaviour network service after Peach (2019).

`__version__` comes from the installed distribution's metadata, whose one source is
`version` in pyproject.toml.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dbn")
except PackageNotFoundError:  # a checkout that was never installed
    __version__ = "0+unknown"
