"""Exceptions and warnings raised by dmpjoin.

Every invalid argument raises a subclass of :class:`ValueError` or :class:`TypeError`
whose message names the problem, so callers can catch either the specific class or the
builtin one.
"""

from __future__ import annotations

__all__ = [
    "DimensionMismatchError",
    "DivergenceWarning",
    "DmpjoinError",
    "FileFormatError",
    "InvalidDemonstrationError",
    "InvalidParameterError",
    "MissingDependencyError",
    "NonFiniteError",
    "NonIncreasingTimeError",
    "ShapeMismatchError",
    "TooFewSamplesError",
    "UnknownCharacterError",
    "UnreachableError",
    "UnstableStepError",
    "UnsupportedVersionError",
    "ZeroLengthMovementError",
]


class DmpjoinError(Exception):
    """Base class of every error dmpjoin raises on purpose."""


class InvalidParameterError(DmpjoinError, ValueError):
    """A hyper-parameter or keyword argument is out of its valid range."""


class InvalidDemonstrationError(DmpjoinError, ValueError):
    """A demonstration cannot be used for learning."""


class NonFiniteError(InvalidDemonstrationError):
    """An array holds NaN or infinite values."""


class TooFewSamplesError(InvalidDemonstrationError):
    """A demonstration has fewer samples than learning needs."""


class NonIncreasingTimeError(InvalidDemonstrationError):
    """Time stamps are not strictly increasing."""


class ShapeMismatchError(DmpjoinError, ValueError):
    """Arrays that must agree in shape do not (a demonstration, a start or goal, ...)."""


class ZeroLengthMovementError(InvalidDemonstrationError):
    """A movement has zero duration or does not move at all."""


class DimensionMismatchError(DmpjoinError, ValueError):
    """Primitives or arrays of different dimensionality were combined."""


class UnstableStepError(DmpjoinError, ValueError):
    """An explicit integrator was asked to use a step size at which it diverges."""


class FileFormatError(DmpjoinError, ValueError):
    """A file is malformed, truncated or not of the expected kind."""


class UnsupportedVersionError(FileFormatError):
    """A file was written by a newer, unknown version of the format."""


class UnknownCharacterError(DmpjoinError, ValueError):
    """Text contains characters the letter set has no glyph for."""

    def __init__(self, characters: str, message: str | None = None) -> None:
        self.characters = characters
        listed = ", ".join(repr(c) for c in characters)
        super().__init__(message or f"no glyph for character(s): {listed}")


class UnreachableError(DmpjoinError, ValueError):
    """A target lies outside a robot's workspace."""


class MissingDependencyError(DmpjoinError, ImportError):
    """An optional dependency is not installed; the message says how to install it."""


class DivergenceWarning(RuntimeWarning):
    """An iterative learning rule stopped because its error grew."""
