"""Figures for the report: each module exposes functions that write a PNG."""
