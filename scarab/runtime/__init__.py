"""Scarab runtime layer."""
