"""woz-console: a Wizard-of-Oz operator console with body-language accessibility sensing."""

__version__ = "0.1.0"
