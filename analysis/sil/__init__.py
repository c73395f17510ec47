"""Software in the loop: every robot's agent in its own OS process over Zenoh, a world
process with the sensors, the unicycles and the recorder (docs/architecture.md, "Software
in the loop")."""
