"""Numeric studies the notebooks display (docs/architecture.md): spectra and stability
regions, Lyapunov certificate tables, theory against simulation. Each function is tested in
``tests/``; the notebooks only call them and show the results."""
