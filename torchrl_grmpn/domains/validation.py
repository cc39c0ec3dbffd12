"""Argument checks shared by the generators, with errors that name the argument and what it must be."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["check_number"]


def check_number(value: object, name: str, low: float = 0, *, strict: bool = True) -> float:
    """``value`` as a float, after checking that it is a finite real number above ``low``.

    Args:
        value: the argument (a Python or numpy int or float; ``bool`` is refused).
        name: the argument's name, for the error message.
        low: the bound; printed as given (``0`` reads "> 0", ``0.0`` reads "> 0.0").
        strict: ``value > low`` if ``True`` (the default: a positive number for ``low = 0``), else
            ``value >= low``.

    Returns:
        ``float(value)``.

    Raises:
        ValueError: ``"{name} must be a finite number > {low}, got {value!r}"`` (``>=`` when not strict)
            for a non-number, a bool, NaN, an infinity or a value out of range.

    Examples:
        >>> check_number(2, "scale")
        2.0
        >>> check_number(0.0, "weight", 0.0, strict=False)
        0.0
        >>> check_number(0, "scale")
        Traceback (most recent call last):
            ...
        ValueError: scale must be a finite number > 0, got 0
    """
    number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    try:
        x = float(value) if number else math.nan
    except OverflowError:  # an int too large for a float is not finite
        x = math.nan
    if not math.isfinite(x) or (x <= low if strict else x < low):
        raise ValueError(f"{name} must be a finite number {'>' if strict else '>='} {low}, got {value!r}")
    return x
