"""Mutation testing of the code the claims rest on (``encircle mutate``).

:mod:`~analysis.mutate.operators` lists and applies mutants of a module's source,
:mod:`~analysis.mutate.hook` serves a mutant to fresh processes, :mod:`~analysis.mutate.mapping`
finds the claims and tests that face a module, :mod:`~analysis.mutate.worker` runs claims by
id, :mod:`~analysis.mutate.runner` runs the whole campaign and scores it
(docs/architecture.md, "Mutation testing of the code").
"""
