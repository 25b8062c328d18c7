"""Bit-exact golden model, float64 reference, plant and closed loop of the TS Fuzzy-PI controller."""

from .formats import Q
from .spec import load_spec, paper_controller
from .general.convert import controller_plan, controller_system_plan, load_controller

__all__ = ["Q", "paper_controller", "load_spec", "load_controller",
           "controller_plan", "controller_system_plan"]
