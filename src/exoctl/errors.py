"""Errors that the command line turns into one clear line and exit status 2."""


class ExoctlError(Exception):
    """Base of every error exoctl raises for bad input."""


class ModelError(ExoctlError, ValueError):
    """A robot model name, file or generator argument is wrong."""


class ConfigError(ExoctlError, ValueError):
    """A configuration file (gains TOML, log) or a design argument is wrong."""
