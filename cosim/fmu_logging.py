"""FMI logger callbacks that collect an FMU's messages for error reports."""
from __future__ import annotations

from ctypes import byref
from dataclasses import dataclass, field

from fmpy import calloc, free
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.logging import addLoggerProxy

STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")  # fmi2Status, by value
STATUS_NAMES = tuple(name.upper() for name in STATUS)  # as the logger reports them


@dataclass
class LogSink:
    """Messages logged by FMU instances: (instance, status name, message) tuples."""

    messages: list[tuple[str, str, str]] = field(default_factory=list)
    echo: bool = False

    def __call__(self, env, instance: bytes, status: int, category: bytes, message: bytes) -> None:
        entry = (instance.decode(errors="replace"), STATUS_NAMES[status],
                 message.decode(errors="replace"))
        self.messages.append(entry)
        if self.echo:
            print(f"[{entry[1]}] {entry[2]}")

    def errors(self, instance: str | None = None) -> list[str]:
        """Messages at ERROR or FATAL status (of one instance, if given)."""
        return [m for i, s, m in self.messages
                if s in ("ERROR", "FATAL") and (instance is None or i == instance)]


def callbacks_for(sink: LogSink) -> fmi2CallbackFunctions:
    """FMI 2.0 callbacks whose logger formats the message and hands it to ``sink``.

    Keep the returned structure alive as long as the instance: it owns the C callbacks.
    """
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(sink)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))  # formats the printf-style message before the sink
    return callbacks
