"""Controllers: passive, static state feedback, dynamic output feedback, and designers."""

from .base import Controller, OutputFeedback, Passive, StateFeedback

__all__ = ["Controller", "Passive", "StateFeedback", "OutputFeedback"]
