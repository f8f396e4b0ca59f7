"""The light room: a simulated world for the Tony Tank light seeker."""

from .room import Room, load_room, room_names
from .world import World

__all__ = ["Room", "World", "load_room", "room_names"]
