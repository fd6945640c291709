"""FMI-free physics of the plants and the actuator: one definition used by the FMUs, the
master, the controllers, the reports and the tests."""
