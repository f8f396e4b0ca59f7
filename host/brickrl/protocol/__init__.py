"""The host side of the host-brick protocol (protocol/brickrl.dbc)."""
