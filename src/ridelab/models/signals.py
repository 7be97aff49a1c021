"""Signal names shared by the library, the CLI, the JSON and the report (SI units in names)."""

from __future__ import annotations

#: The 14 performance signals (docs/nomenclature.md), with the paper's symbol.
SIGNALS: dict[str, str] = {
    "head_acc_m_s2": "x7''",
    "chest_acc_m_s2": "x6''",
    "waist_acc_m_s2": "x5''",
    "hip_acc_m_s2": "x4''",
    "seat_acc_m_s2": "x3''",
    "pitch_acc_rad_s2": "theta''",
    "body_acc_front_m_s2": "x8''",
    "body_acc_rear_m_s2": "x9''",
    "sws_front_m": "x8 - x1",
    "sws_rear_m": "x9 - x2",
    "dtd_front_m": "x1 - x01",
    "dtd_rear_m": "x2 - x02",
    "force_front_n": "u1",
    "force_rear_n": "u2",
}

SIGNAL_DESCRIPTIONS: dict[str, str] = {
    "head_acc_m_s2": "head and neck acceleration",
    "chest_acc_m_s2": "chest acceleration",
    "waist_acc_m_s2": "waist acceleration",
    "hip_acc_m_s2": "hip and thigh (seat surface) acceleration",
    "seat_acc_m_s2": "seat acceleration",
    "pitch_acc_rad_s2": "body pitch acceleration",
    "body_acc_front_m_s2": "body acceleration over the front axle",
    "body_acc_rear_m_s2": "body acceleration over the rear axle",
    "sws_front_m": "suspension working space, front",
    "sws_rear_m": "suspension working space, rear",
    "dtd_front_m": "dynamic tire deflection, front",
    "dtd_rear_m": "dynamic tire deflection, rear",
    "force_front_n": "front actuator force",
    "force_rear_n": "rear actuator force",
}

#: The 12 indices of the paper's Table 4, in the table's row order.
TABLE4_INDICES: tuple[str, ...] = (
    "head_acc_m_s2", "hip_acc_m_s2", "pitch_acc_rad_s2", "seat_acc_m_s2", "waist_acc_m_s2",
    "chest_acc_m_s2", "body_acc_front_m_s2", "sws_front_m", "dtd_front_m",
    "body_acc_rear_m_s2", "sws_rear_m", "dtd_rear_m",
)

#: The 9 performance outputs of eq (55), in the paper's order (rho_1 ... rho_9).
L2_PERFORMANCE_OUTPUTS: tuple[str, ...] = (
    "head_acc_m_s2", "hip_acc_m_s2", "pitch_acc_rad_s2", "body_acc_front_m_s2", "sws_front_m",
    "dtd_front_m", "body_acc_rear_m_s2", "sws_rear_m", "dtd_rear_m",
)

#: The 6 practical measurements of eq (74), in the paper's order.
MEASUREMENTS: tuple[str, ...] = (
    "body_acc_front_m_s2", "sws_front_m", "dtd_front_m",
    "body_acc_rear_m_s2", "sws_rear_m", "dtd_rear_m",
)

#: Control inputs (actuator forces, upward on the body, downward on the wheel) and the road noise.
CONTROL_INPUTS: tuple[str, ...] = ("force_front_n", "force_rear_n")
ROAD_NOISE = "road_noise"
ROAD_NOISE_REAR = "road_noise_rear"

#: Half car without driver: the signals it has.
HALF_CAR_SIGNALS: tuple[str, ...] = (
    "pitch_acc_rad_s2", "body_acc_front_m_s2", "body_acc_rear_m_s2", "sws_front_m",
    "sws_rear_m", "dtd_front_m", "dtd_rear_m", "force_front_n", "force_rear_n",
)


def unit_of(name: str) -> str:
    """The SI unit encoded in a signal name."""
    for suffix, unit in (("_m_s2", "m/s^2"), ("_rad_s2", "rad/s^2"), ("_m_s", "m/s"),
                         ("_rad_s", "rad/s"), ("_rad", "rad"), ("_m", "m"), ("_n", "N"),
                         ("_w", "W"), ("_a", "A")):
        if name.endswith(suffix):
            return unit
    return "1"
