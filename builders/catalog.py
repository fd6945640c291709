"""The FMUs this project builds: FMU name -> the slave class that implements it."""
from __future__ import annotations

CATALOG: dict[str, str] = {
    "Pendubot": "fmus.slaves.pendubot:Pendubot",
    "RotaryPendulum": "fmus.slaves.rotary_pendulum:RotaryPendulum",
    "MotorGearbox": "fmus.slaves.motor_gearbox:MotorGearbox",
    "StateFeedback": "fmus.slaves.state_feedback:StateFeedback",
    "Sine": "fmus.slaves.sine:Sine",
    "FirstOrderLag": "fmus.slaves.first_order_lag:FirstOrderLag",
}
