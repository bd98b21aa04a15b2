"""Scarab: robot controllers as declarative, typed, glitch-free dataflow."""

__version__ = "0.1.0"
