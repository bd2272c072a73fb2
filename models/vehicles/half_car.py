"""Half car (heave and pitch) of the same passenger car on two ftcas tires or point-contact tires.

    ftcas inspect models/vehicles/half_car.py --option point_contact=1

Body 800 kg, pitch inertia 1100 kg m^2, CG 1.2 m behind the front axle and 1.5 m ahead of the rear;
the rear wheel starts a wheelbase behind the front one, so both cross the same road.
"""
from pathlib import Path

from ftcas.road import road_from_spec
from ftcas.vehicle.setups import HalfCarData, half_car, study_tire

TIRE = Path(__file__).resolve().parents[1] / "passenger_205_55R16.tir"


def build_system(point_contact: bool = False, smooth: bool = False, speed_kmh: float = 40.0,
                 road: str = "bump:height=0.02,length=1.0,x0=2.72", segments: int = 24, blocks: int = 10):
    tire = None if point_contact else study_tire(TIRE, segments, blocks)
    return half_car(tire, HalfCarData(), road_from_spec(road), speed_kmh / 3.6, smooth=smooth).system
