"""Scarab cli layer."""
