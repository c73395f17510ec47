"""encircle_core: the runtime of the encircle suite (docs/architecture.md).

The front door, in the manner of python-control's ``import control as ct``::

    import encircle_core as ec
    sc = ec.load_scenario("paper-fig4")          # a built-in name or a YAML path
    run = ec.simulate(sc.with_gains(K_phi=0.2), duration=100.0, localization="ideal")
    run.save("out/dir"); again = ec.load_run("out/dir")

Names are loaded on first use (PEP 562), so that ``import encircle_core`` and the
command line start fast; :data:`__all__` lists every public name.
"""

from __future__ import annotations

from encircle_core.lazy import lazy_exports

#: Public name -> the module that defines it.
_EXPORTS: dict[str, str] = {
    "ConfigError": "encircle_core.errors",
    "SimulationError": "encircle_core.errors",
    "GAIN_NAMES": "encircle_core.sim.scenario",
    "PARAMETER_NAMES": "encircle_core.sim.scenario",
    "Scenario": "encircle_core.sim.scenario",
    "builtin_names": "encircle_core.sim.builtin",
    "load_scenario": "encircle_core.sim.scenario",
    "parse_scenario": "encircle_core.sim.scenario",
    "scenario_from_dict": "encircle_core.sim.scenario",
    "LOCALIZATION_MODES": "encircle_core.sim.simulate",
    "simulate": "encircle_core.sim.simulate",
    "Run": "encircle_core.sim.run",
    "load_run": "encircle_core.sim.run",
    "run_metrics": "encircle_core.sim.metrics",
    "Agent": "encircle_core.sim.robot_agent",
    "Carrier": "encircle_core.sim.robot_agent",
    "Broadcast": "encircle_core.sim.messages",
    "Message": "encircle_core.sim.messages",
    "PhaseMessage": "encircle_core.sim.messages",
    "Command": "encircle_core.sim.messages",
    "Team": "encircle_core.sim.team",
    "SensorWorld": "encircle_core.sim.sensor_world",
    "TARGET": "encircle_core.sim.agent",
    "unicycle_step": "encircle_core.control.unicycle",
    "formation_series": "encircle_core.sim.metrics",
}

__all__ = sorted(_EXPORTS)
# ec.__version__, read from the package metadata on first use (encircle_core/version.py)
_EXPORTS["__version__"] = "encircle_core.version"


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
