"""modbot's version (`modbot.__version__`): a leaf module, so the run store, robot files and
`modbot --version` read it without importing the package's public API."""

__version__ = "0.1.0"
