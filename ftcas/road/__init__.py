"""Roads: height, normal, surface velocity and friction factor at (x, y, t), as CasADi expressions.

A road is evaluated inside every tread block's kernel, so it is compiled into the generated C
with the tire: no Python in the loop. Geometry is fixed when the model is built; what changes
during a run (friction scaling, a hydropulser's height, a flat belt's speed) is an input.
"""
from .surfaces import (Cleat, Drum, FlatBelt, FlatRoad, Hydropulser, Road, Sine, Surface, road_from_spec)

__all__ = ["Road", "Surface", "FlatRoad", "Cleat", "Sine", "Drum", "FlatBelt", "Hydropulser", "road_from_spec"]
