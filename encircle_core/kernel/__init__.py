"""Compiled (numba) kernels of the hot loops; each has a plain reference elsewhere."""
