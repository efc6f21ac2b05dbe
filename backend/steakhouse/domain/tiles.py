"""Grid characters and the objects of the Steakhouse domain (Overcooked-AI convention)."""

from __future__ import annotations

from typing import Final

FLOOR: Final = " "
COUNTER: Final = "X"
ONION_DISPENSER: Final = "O"
MEAT_DISPENSER: Final = "M"
PLATE_DISPENSER: Final = "D"  # hands out dirty plates
SINK: Final = "W"
BOARD: Final = "B"  # chopping board
GRILL: Final = "P"
SERVING: Final = "S"
HUMAN_START: Final = "1"
ROBOT_START: Final = "2"

# Every kitchen has at least one of each (layout validation; generated kitchens place them).
REQUIRED_STATIONS: Final = (ONION_DISPENSER, MEAT_DISPENSER, PLATE_DISPENSER, SINK, BOARD, GRILL, SERVING)
# The four grid steps (dx, dy): up, down, left, right.
NEIGHBOURS: Final[tuple[tuple[int, int], ...]] = ((0, -1), (0, 1), (-1, 0), (1, 0))

STATIONS: Final = frozenset({ONION_DISPENSER, MEAT_DISPENSER, PLATE_DISPENSER, SINK, BOARD, GRILL, SERVING})
KNOWN_CHARS: Final = frozenset({FLOOR, COUNTER, HUMAN_START, ROBOT_START}) | STATIONS
WALKABLE: Final = frozenset({FLOOR, HUMAN_START, ROBOT_START})

DISPENSED: Final = {ONION_DISPENSER: "onion", MEAT_DISPENSER: "meat", PLATE_DISPENSER: "plate"}

# Objects an agent can hold or a counter can carry.
MEAT: Final = "meat"
ONION: Final = "onion"
DIRTY_PLATE: Final = "plate"
CLEAN_PLATE: Final = "clean_plate"
STEAK_PLATE: Final = "steak_plate"  # a clean plate with a cooked steak on it
DISH: Final = "dish"  # plated steak with garnish, ready to serve

STATION_NAMES: Final = {
    ONION_DISPENSER: "onion dispenser",
    MEAT_DISPENSER: "meat dispenser",
    PLATE_DISPENSER: "plate dispenser",
    SINK: "sink",
    BOARD: "chopping board",
    GRILL: "grill",
    SERVING: "serving counter",
}
