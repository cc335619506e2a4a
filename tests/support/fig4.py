"""The paper's Fig. 4 as a script: the sensor blocks and looking answers it shows.

The script is read from the golden log itself (tests/golden/fig4.log, the figure's
fourteen printed steps with the elided middle skipped), so the test data and the
expected output cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from server.actions.executor import Operator, SensorBlock, Sighting
from server.wire.protocol import parse_operator

FIG4_LOG = Path(__file__).parents[1] / "golden" / "fig4.log"
_LABELS = ("Current_Direction ", "Current_Xcoodination ", "Current_Ycoodination ",
           "Object_exists:0none,1exist ")


@dataclass
class Script:
    blocks: list[SensorBlock]
    looks: list[Sighting]
    operators: list[Operator]  # what the decision program must send, looking_Qbo included
    log: list[str]


def fig4_script() -> Script:
    log = FIG4_LOG.read_text(encoding="ascii").splitlines()
    blocks, looks, operators = [], [], []
    i = 0
    while i < len(log):
        values = [log[i + k].removeprefix(_LABELS[k]) for k in range(4)]
        blocks.append(SensorBlock(float(values[0]), float(values[1]), float(values[2]),
                                  values[3] == "1"))
        i += 4
        if log[i] in ("target found", "target not found"):
            operators.append(Operator("looking_Qbo"))
            operator = parse_operator(log[i + 1].encode())
            found = log[i] == "target found"
            looks.append(Sighting(found, operator.direction_deg if found else 0.0))
            i += 1
        operators.append(parse_operator(log[i].encode()))
        i += 1
    assert str(operators[0]) == "none", "Fig. 4 begins with the first-time `none`"
    return Script(blocks, looks, operators, log)
