"""Scarab dsl layer."""
