"""The encirclement controller of Fig. 1: ring ordering, exosystems, flatness map, DFL."""
