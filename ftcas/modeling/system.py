"""Compose element arrays into a system and flatten it (the one compile step).

    sys = System("chain")
    masses = sys.add("mass", Mass(), count=n, m=1.0)
    springs = sys.add("spring", Spring(), count=n + 1, k=k)
    sys.connect(springs.port("a")[1:], masses.port("x"))
    sys.connect(springs.port("b")[:-1], masses.port("x"))
    sys.ground(springs.port("a")[0]); sys.ground(springs.port("b")[-1])
    flat = sys.flatten()

Connections are vectorised (index arrays), so a ring of 360 segments with 40 tread blocks each
is a handful of calls, and the flattened system keeps one kernel per component type.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError
from .component import Component
from .kernel import Kernel, compile_kernel


@dataclass
class PortSelection:
    array: "ElementArray"
    port: str
    elements: np.ndarray

    def __getitem__(self, sel) -> "PortSelection":
        return PortSelection(self.array, self.port, np.atleast_1d(self.elements[sel]))

    def __len__(self) -> int:
        return len(self.elements)

    @property
    def label(self) -> str:
        return f"{self.array.name}.{self.port}"


class ElementArray:
    """``count`` elements of one component, with per-element parameter values and starts."""

    def __init__(self, system: "System", name: str, component: Component, count: int, kernel: Kernel,
                 params: dict[str, float | np.ndarray]):
        self.system = system
        self.name = name
        self.component = component
        self.count = count
        self.kernel = kernel
        self.params: dict[str, np.ndarray] = {}
        self.starts: dict[str, np.ndarray] = {}
        builder = kernel.builder
        unknown = set(params) - set(builder.parameters)
        if unknown:
            raise ModelError(f"{name} ({component.name}): unknown parameter(s) {sorted(unknown)}; "
                             f"it has {sorted(builder.parameters)}")
        for pname, par in builder.parameters.items():
            value = params.get(pname, par.default)
            if value is None:
                raise ModelError(f"{name} ({component.name}): parameter {pname!r} has no default; give {pname}=...")
            self.set_parameter(pname, value)
        for vname, var in builder.variables.items():
            self.starts[vname] = np.full(count, var.start)

    def set_parameter(self, pname: str, value) -> None:
        par = self.kernel.builder.parameters.get(pname)
        if par is None:
            raise ModelError(f"{self.name}: no parameter {pname!r}")
        arr = np.broadcast_to(np.asarray(value, dtype=float), (self.count,)).copy() \
            if np.ndim(value) == 0 or np.size(value) == self.count else None
        if arr is None:
            raise ModelError(f"{self.name}.{pname}: expected a scalar or {self.count} values, got shape {np.shape(value)}")
        bad = ~np.isfinite(arr)
        if bad.any():
            raise ModelError(f"{self.name}[{int(np.argmax(bad))}].{pname}: parameter is not a finite number ({arr[bad][0]})")
        checks = []
        if par.positive:
            checks.append((arr <= 0, "must be > 0"))
        if par.min is not None:
            checks.append((arr < par.min, f"must be >= {par.min:g}"))
        if par.max is not None:
            checks.append((arr > par.max, f"must be <= {par.max:g}"))
        for mask, rule in checks:
            if mask.any():
                i = int(np.argmax(mask))
                unit = f" {par.unit}" if par.unit else ""
                raise ModelError(f"{self.name}[{i}].{pname} = {arr[i]:g}{unit}: {rule} ({self.component.name})")
        self.params[pname] = arr

    def set_start(self, vname: str, value) -> None:
        if vname not in self.starts:
            raise ModelError(f"{self.name}: no variable {vname!r}")
        self.starts[vname] = np.broadcast_to(np.asarray(value, dtype=float), (self.count,)).copy()

    def port(self, name: str) -> PortSelection:
        b = self.kernel.builder
        if name not in b.ports and name not in b.exposed:
            raise ModelError(f"{self.name} ({self.component.name}) has no port {name!r}; "
                             f"ports: {sorted(b.ports)}, exposed: {sorted(b.exposed)}")
        return PortSelection(self, name, np.arange(self.count))

    def param_matrix(self) -> np.ndarray:
        """count x np, element-major, in the kernel's parameter order."""
        names = self.kernel.param_names
        if not names:
            return np.zeros((self.count, 0))
        return np.column_stack([self.params[n] for n in names])


@dataclass
class GlobalOutput:
    name: str
    terms: list[tuple[str, str, np.ndarray]]     # (array, output, element indices), summed


@dataclass
class CyclicSymmetry:
    """The system looks the same after its phase angle grows by 2 pi / period, with element e of each array
    in ``shifts`` in the place of element e + shift (mod count) and every other array left as it is (a tire
    ring rolled on by one segment: the contact patch one node further). The phase is atan2(y, x) of two
    linear forms of the inputs, ``phase_y`` and ``phase_x`` ({input name: coefficient}, "" the constant), plus
    ``phase_unknowns`` ({unknown's name, "array[e].variable": coefficient}: a free rim's spin angle), unknowns
    the symmetry leaves in place.
    The compiled step keeps its LU factors while the phase moves on by solving with them in the shifted
    numbering (NewtonOptions.cyclic_reuse_steps). Element values may differ (imperfections): only the step's cost
    depends on how alike they are."""
    period: int
    shifts: dict[str, int]
    phase_y: dict[str, float]
    phase_x: dict[str, float]
    required: bool = True     # False: flatten leaves a symmetry its arrays do not have out (FlatModel.symmetry_note)
    phase_unknowns: dict[str, float] = field(default_factory=dict)


@dataclass
class System:
    name: str
    arrays: dict[str, ElementArray] = field(default_factory=dict)
    connections: list[tuple[PortSelection, PortSelection | None]] = field(default_factory=list)
    global_outputs: dict[str, GlobalOutput] = field(default_factory=dict)
    # global outputs a coupled host reads after every step (a tire's hub wrench): the compiled step computes
    # the outputs of the elements that feed them with the fewest kernel calls (flat._fused_arrays)
    step_outputs: set[str] = field(default_factory=set)
    symmetry: CyclicSymmetry | None = None
    _kernels: dict[tuple, Kernel] = field(default_factory=dict)

    def add(self, name: str, component: Component, count: int = 1, **params) -> ElementArray:
        if not name.isidentifier():
            raise ModelError(f"element array name {name!r} must be an identifier")
        if name in self.arrays:
            raise ModelError(f"{self.name}: element array {name!r} added twice")
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise ModelError(f"{name}: count must be a positive integer, got {count!r}")
        key = component.structure_key()
        if key not in self._kernels:
            self._kernels[key] = compile_kernel(component, f"k{len(self._kernels)}")
        arr = ElementArray(self, name, component, int(count), self._kernels[key], params)
        self.arrays[name] = arr
        return arr

    def connect(self, port: PortSelection, target: PortSelection) -> None:
        """Bind external ``port`` entries of one array to exposed variables of another, element by element."""
        pb = port.array.kernel.builder
        tb = target.array.kernel.builder
        if port.port not in pb.ports:
            raise ModelError(f"{port.label} is not an external port (connect(port, exposed_variables))")
        if target.port not in tb.exposed:
            raise ModelError(f"{target.label} is not an exposed port of owned variables")
        p, t = pb.ports[port.port], tb.exposed[target.port]
        if p.kind != t.kind or p.size != len(t.variables):
            raise ModelError(f"cannot connect {port.label} ({p.size} {p.kind}) to {target.label} "
                             f"({len(t.variables)} {t.kind})")
        if len(port) != len(target):
            raise ModelError(f"connect {port.label}: {len(port)} elements against {len(target)} of {target.label}")
        self.connections.append((port, target))

    def ground(self, port: PortSelection) -> None:
        """Tie port entries to a fixed zero (a clamped end)."""
        if port.port not in port.array.kernel.builder.ports:
            raise ModelError(f"{port.label} is not an external port")
        self.connections.append((port, None))

    def output(self, name: str, array: ElementArray, output: str, elements=None, every_step: bool = False) -> None:
        """A global output: the sum of one per-element output over ``elements`` (all by default).
        ``every_step``: one a coupled host reads after every step (``step_outputs``)."""
        if output not in array.kernel.output_names:
            raise ModelError(f"{array.name} has no output {output!r}; it has {array.kernel.output_names}")
        idx = np.arange(array.count) if elements is None else np.atleast_1d(np.asarray(elements, dtype=int))
        go = self.global_outputs.setdefault(name, GlobalOutput(name, []))
        go.terms.append((array.name, output, idx))
        if every_step:
            self.step_outputs.add(name)

    def cyclic_symmetry(self, period: int, shifts: dict[str, int], phase_y: dict[str, float],
                        phase_x: dict[str, float], required: bool = True,
                        phase_unknowns: dict[str, float] | None = None) -> None:
        """Declare a :class:`CyclicSymmetry` (flatten checks that it carries every element's unknowns onto
        those of its image: an error where it does not, or with ``required`` False the symmetry left out)."""
        if isinstance(period, bool) or not isinstance(period, (int, np.integer)) or period < 2:
            raise ModelError(f"{self.name}: cyclic symmetry period must be an integer >= 2, got {period!r}")
        for name, shift in shifts.items():
            arr = self.arrays.get(name)
            if arr is None:
                raise ModelError(f"{self.name}: cyclic symmetry names no element array {name!r}")
            if arr.count != shift * period:
                raise ModelError(f"{self.name}: cyclic symmetry: {name} has {arr.count} elements, not "
                                 f"{shift} per period step x {period}")
        self.symmetry = CyclicSymmetry(int(period), dict(shifts), dict(phase_y), dict(phase_x), required,
                                       dict(phase_unknowns or {}))

    def flatten(self, **options):
        from .flat import flatten
        return flatten(self, **options)
