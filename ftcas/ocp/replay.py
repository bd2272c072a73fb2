"""Running a control sequence in the compiled (full, non-smooth) simulation and costing the run."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Run:
    t: np.ndarray                # node times 1..N
    outputs: dict                # global output name -> N values
    states: np.ndarray | None    # (N + 1) x node state size, when recorded
    stats: dict


def node_state(inst) -> np.ndarray:
    """The node state [x; v; acc] of a compiled instance (as the transcription lays it out)."""
    _, x, v, acc, _, _ = inst._state()
    return np.concatenate([x, v, acc])


def run_controls(model, inst, h: float, steps: int, controls: np.ndarray | None = None,
                 feedback=None, record_states: bool = False) -> Run:
    """Step ``inst`` (a compiled instance of ``model``) ``steps`` times with commands ``controls``
    (steps x n_controls; zeros if None) or, with ``feedback(t, outputs) -> commands``, in closed loop
    on the outputs after each step (a controller that sees the last step's measurements)."""
    f = inst.flat
    names = f.global_output_names
    t0 = inst.time
    t = t0 + h * np.arange(1, steps + 1)
    nc = len(model.control_inputs)
    commands = np.zeros((steps, nc)) if controls is None else np.asarray(controls, float).reshape(steps, nc)
    if feedback is None and not record_states:
        rows = model.input_rows(t, commands)
        res = inst.simulate(steps, h, u=rows, record_x=False, record_outputs="global")
        outputs = {n: res.g[:, i] for i, n in enumerate(names)}
        return Run(t, outputs, None, inst.stats())
    g = np.zeros((steps, len(names)))
    states = [node_state(inst)] if record_states else None
    last = dict(zip(names, inst.outputs()[1]))
    for k in range(steps):
        if feedback is not None:
            commands[k] = feedback(t[k] - h, last)
        inst.step(h, model.input_rows(t[k:k + 1], commands[k:k + 1])[0])
        g[k] = inst.outputs()[1]
        last = dict(zip(names, g[k]))
        if record_states:
            states.append(node_state(inst))
    outputs = {n: g[:, i] for i, n in enumerate(names)}
    outputs["commands"] = commands
    return Run(t, outputs, np.array(states) if record_states else None, inst.stats())
