"""Arm models: thesis parameters, URDF -> MultibodyPlant, spring, friction, fast path."""

from .model import ArmModel, load_arm
from .armfile import ARMS
from .params import ArmParams

__all__ = ["ARMS", "ArmModel", "ArmParams", "load_arm"]
