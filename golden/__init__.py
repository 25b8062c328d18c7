"""Bit-exact golden model, float64 reference, plant and closed loop of the TS Fuzzy-PI controller."""

from .formats import Q
from .spec import ControllerSpec, MembershipFunction, load_spec
from .general.convert import controller_plan, controller_system_plan, paper_controller

__all__ = ["Q", "ControllerSpec", "MembershipFunction", "paper_controller", "load_spec",
           "controller_plan", "controller_system_plan"]
