"""The host side of the host-brick protocol (protocol/brickrl.dbc).

The DBC read once (`dbcload`, `defs`); byte framings for serial and IR links
(`framing`) and their air time (`airtime`); signed frames (`mac`, `auth`)
and pairing over the air (`pairing`);
opening ports (`lines`); python-can buses over byte links (`buses`); the
client (`client`, with `chunked` transfers and `errors`); traffic logs
(`traffic`); the C brick in-process (`cbrick`, build/host/libbrick.so) and a
brick-and-client pair on any transport (`loopback`).

May import python-can, can-isotp, cantools, pyserial, cobs, cryptography, brickrl.core and
brickrl's top modules; never tasks, tables or anything that trains."""
