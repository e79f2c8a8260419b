"""Errors raised by dock_learning."""

from __future__ import annotations

__all__ = ['ConfigError', 'DockLearningError', 'SampleError']


class DockLearningError(Exception):
    """Base class of every error dock_learning raises on purpose."""


class ConfigError(DockLearningError, ValueError):
    """An unknown algorithm or basis, or a hyperparameter out of range."""


class SampleError(DockLearningError, ValueError):
    """An observation of the wrong shape, an action out of range or a non-finite reward."""
