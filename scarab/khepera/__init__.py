"""Scarab khepera layer."""
