"""Controllers: passive, static state feedback, dynamic output feedback, and designers."""

from .base import Controller, OutputFeedback, Passive, StateFeedback

__all__ = ["Controller", "Passive", "StateFeedback", "OutputFeedback"]

from .evaluation import Evaluation, evaluate
from .lqg import LQGDesign, LQGWeights, SensorNoise

__all__ += ["LQGDesign", "LQGWeights", "SensorNoise", "Evaluation", "evaluate"]
