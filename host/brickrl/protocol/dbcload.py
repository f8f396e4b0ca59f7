"""Loading brickrl.dbc the one way both sides use (the host's defs and the
firmware build's protocol/gen.py): cantools, strict, and the shared choice
tables filled in. A signal whose `ChoicesOf` attribute names another
signal ("Ack.status") takes that signal's choices, so a table such as the
status codes that Ack and Error both carry is written once. Imports
nothing of the project: gen.py runs it before anything is installed."""

from __future__ import annotations

import cantools
from cantools.database.can import Database


def _share_choices(db: Database) -> Database:
    for msg in db.messages:
        for sig in msg.signals:
            attrs = sig.dbc.attributes if sig.dbc else {}
            if "ChoicesOf" not in attrs or not attrs["ChoicesOf"].value:
                continue
            ref = str(attrs["ChoicesOf"].value)
            name, _, signal = ref.partition(".")
            try:
                src = db.get_message_by_name(name).get_signal_by_name(signal)
            except KeyError:
                raise ValueError(f"{msg.name}.{sig.name}: ChoicesOf names {ref!r}, no such signal") from None
            if sig.choices:
                raise ValueError(f"{msg.name}.{sig.name}: choices of its own and ChoicesOf {ref!r}")
            if not src.choices:
                raise ValueError(f"{msg.name}.{sig.name}: ChoicesOf {ref!r}, which has no choices")
            sig.choices = dict(src.choices)
    return db


def load_text(text: str) -> Database:
    return _share_choices(cantools.database.load_string(text, database_format="dbc", strict=True))
