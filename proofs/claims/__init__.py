"""Claim modules: each exports ``CLAIMS`` (see :mod:`proofs.registry`)."""
