"""The one error the brick link raises for a refusal or a silence (its own
module: the client and the chunked transfers both raise it)."""


class ProtocolError(RuntimeError):
    """The brick refused, or never answered; the message says which."""


class BrickSilent(ProtocolError):
    """A brick heard before has gone quiet: no retry will be answered."""
