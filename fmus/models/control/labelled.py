"""Integer enumerations that the FMUs take as Integer parameters and the reports print by name."""
from __future__ import annotations

from enum import IntEnum
from typing import TypeVar

E = TypeVar("E", bound="LabelledEnum")


class LabelledEnum(IntEnum):
    """An IntEnum whose members are named by their lower-case label as well as their value.

    Subclasses set ``what`` (the word the error message uses: "mode", "configuration").
    """

    @property
    def label(self) -> str:
        """The member's name in lower case, as the FMUs and the reports print it."""
        return self.name.lower()

    @classmethod
    def parse(cls: type[E], value: int | str) -> E:
        """The member named by its integer value or its label.

        Raises
        ------
        ValueError
            If ``value`` names no member; the message lists them.
        """
        if isinstance(value, str):
            for member in cls:
                if member.label == value:
                    return member
        elif isinstance(value, int) and not isinstance(value, bool) and value in cls._value2member_map_:
            return cls(value)
        choices = ", ".join(f"{m.value} ({m.label})" for m in cls)
        raise ValueError(f"{cls.what()} {value!r}: expected one of {choices}")

    @classmethod
    def what(cls) -> str:
        """The word for a member in messages (the class name in lower case by default)."""
        return cls.__name__.lower()
