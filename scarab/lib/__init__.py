"""Scarab lib layer."""
