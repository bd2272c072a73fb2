"""Quarter car of a 1.7 t passenger car on the default ftcas tire (or a point-contact tire).

    ftcas inspect models/vehicles/quarter_car.py
    ftcas ocp quarter-car            # the controller study on this set-up

The body (400 kg) sits on a 25 kN/m spring, a 1.5 kN s/m damper and a force actuator (5 ms lag);
the wheel is the tire's free rim (40 kg unsprung with the belt), guided along x at the speed.
"""
from pathlib import Path

from ftcas.road import road_from_spec
from ftcas.vehicle.setups import QuarterCarData, quarter_car, study_tire

TIRE = Path(__file__).resolve().parents[1] / "passenger_205_55R16.tir"


def build_system(point_contact: bool = False, smooth: bool = False, speed_kmh: float = 40.0,
                 road: str = "bump:height=0.02,length=1.0,x0=2.72", segments: int = 24, blocks: int = 10):
    tire = None if point_contact else study_tire(TIRE, segments, blocks)
    return quarter_car(tire, QuarterCarData(), road_from_spec(road), speed_kmh / 3.6, smooth=smooth).system
