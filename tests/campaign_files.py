"""The small campaign files several test modules write: a short move of the paper's crane in a
JONSWAP sea under TP-SMC and a second controller, with a [campaign] table of the caller's."""

MOVE = """
[move]
start = [0.0, 0.0, 10.0]
target = [2.0, 3.0, 9.0]
duration = 3.0
"""


def campaign_text(
    campaign: str,
    *,
    title: str = "test",
    duration: float = 8.0,
    dt: float = 0.01,
    n_components: int = 30,
    second: str = "tp-pd",
    ship: str = "",
) -> str:
    """A campaign file: the move above in a JONSWAP sea of ``n_components`` (Hs 1 m, Tp 8 s and
    any further ``ship`` keys), TP-SMC and the ``second`` controller kind, then ``campaign``
    (its [campaign] tables, verbatim)."""
    labels = {"tp-pd": "TP-PD", "asmc": "ASMC"}
    return f"""
title = "{title}"
duration = {duration!r}
dt = {dt!r}
{MOVE}
[ship]
kind = "jonswap"
hs = 1.0
tp = 8.0
n_components = {n_components}
{ship}
[[run]]
label = "TP-SMC"
controller = {{ kind = "tp-smc" }}

[[run]]
label = "{labels[second]}"
controller = {{ kind = "{second}" }}

{campaign}
"""
