"""Equation-based components: the "Modelica-like" layer.

A :class:`Component` is an element *type*. Its :meth:`Component.define` declares, once,
parameters, owned variables (second-order degrees of freedom with inertia, first-order states,
algebraic variables), discrete modes, inputs, ports and the equations that tie them together, all
as CasADi SX expressions. A :class:`~ftcas.modeling.system.System` instantiates a component as
an array of ``count`` elements (belt segments, tread blocks...) and connects ports; the compile
step turns each component into one kernel that the generated C applies element by element.

Sign convention (the finite-element one): every equation contributes to the residual of the
variable it acts on,

    dofs:       M a + sum(-applied forces) = 0
    states:     C z' + sum(-rates)         = 0
    algebraic:  sum(residual expressions)  = 0

so :meth:`ElementBuilder.apply` adds a force, :meth:`ElementBuilder.der` a rate (a flux when
several elements feed one state) and :meth:`ElementBuilder.residual` an algebraic equation term.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from ..errors import ModelError

KINDS = ("dof", "state", "algebraic")


@dataclass
class Parameter:
    name: str
    default: float | None
    unit: str = ""
    min: float | None = None
    max: float | None = None
    positive: bool = False
    doc: str = ""
    sym: ca.SX = field(default=None, repr=False)


@dataclass
class Variable:
    """A variable owned by each element of a component (one global unknown per element)."""
    name: str
    kind: str                      # "dof" | "state" | "algebraic"
    start: float = 0.0
    nominal: float = 1.0           # scale for the Newton convergence test
    unit: str = ""
    doc: str = ""
    sym: ca.SX = field(default=None, repr=False)      # position / state / algebraic value
    vel: ca.SX = field(default=None, repr=False)      # velocity (dofs only)
    accel: ca.SX = field(default=None, repr=False)    # acceleration (dofs only)

    @property
    def q(self) -> ca.SX:
        return self.sym

    @property
    def v(self) -> ca.SX:
        if self.kind != "dof":
            raise ModelError(f"variable {self.name!r} is a {self.kind}, it has no velocity")
        return self.vel

    @property
    def a(self) -> ca.SX:
        """Acceleration, for inertia that depends on the state (rotating or moving frames)."""
        if self.kind != "dof":
            raise ModelError(f"variable {self.name!r} is a {self.kind}, it has no acceleration")
        return self.accel

    @property
    def value(self) -> ca.SX:
        return self.sym


@dataclass
class Port:
    """A connector: a reference to ``size`` variables of ``kind`` owned by some other element.

    Connecting a port to another element's exposed variables makes the potentials (positions,
    temperatures) equal and adds this element's flows (forces, heat fluxes) to theirs.
    """
    name: str
    kind: str
    size: int
    doc: str = ""
    syms: list = field(default_factory=list, repr=False)
    vels: list = field(default_factory=list, repr=False)
    accels: list = field(default_factory=list, repr=False)

    @property
    def q(self) -> ca.SX:
        return ca.vertcat(*self.syms)

    @property
    def v(self) -> ca.SX:
        if self.kind != "dof":
            raise ModelError(f"port {self.name!r} connects {self.kind} variables, it has no velocity")
        return ca.vertcat(*self.vels)

    @property
    def a(self) -> ca.SX:
        if self.kind != "dof":
            raise ModelError(f"port {self.name!r} connects {self.kind} variables, it has no acceleration")
        return ca.vertcat(*self.accels)

    @property
    def value(self) -> ca.SX:
        return self.q

    def __getitem__(self, i: int) -> "PortEntry":
        if not 0 <= i < self.size:
            raise ModelError(f"port {self.name!r} has {self.size} entries, index {i} is out of range")
        return PortEntry(self, i)


@dataclass(frozen=True)
class PortEntry:
    port: Port
    index: int

    @property
    def q(self):
        return self.port.syms[self.index]

    @property
    def v(self):
        return self.port.vels[self.index]

    @property
    def a(self):
        return self.port.accels[self.index]


@dataclass
class Exposed:
    """Owned variables made connectable under a name (the other side of a :class:`Port`)."""
    name: str
    kind: str
    variables: list[str]


class ElementBuilder:
    """Collects what one component declares. Handed to :meth:`Component.define`."""

    def __init__(self, component_name: str):
        self.component_name = component_name
        self.parameters: dict[str, Parameter] = {}
        self.variables: dict[str, Variable] = {}
        self.ports: dict[str, Port] = {}
        self.exposed: dict[str, Exposed] = {}
        self.modes: dict[str, tuple[ca.SX, float]] = {}
        self.mode_updates: dict[str, ca.SX] = {}
        self.inputs: dict[str, tuple[ca.SX, float, str]] = {}
        self.outputs: dict[str, ca.SX] = {}
        self.time = ca.SX.sym("t")
        #: (cq, cv, ca, cz, cw, h): Jacobian coefficients of the integrator and the step size
        self.coefficients = ca.SX.sym("c", 6)
        # (target key, expression): target key is ("var", name) or ("port", name, index)
        self.contributions: list[tuple[tuple, ca.SX]] = []
        # (point, force, ports) of apply_at: generalized forces -(d point / d q_port)^T force on the ports
        self.point_forces: list[tuple[ca.SX, ca.SX, tuple[Port, ...]]] = []
        self.mass_terms: list[tuple[list[tuple], ca.SX]] = []
        #: helpers that build shared sub-expressions once per element (e.g. the rim frame) keep them here
        self.shared: dict[str, object] = {}
        self.activity: ca.SX | None = None
        self.activity_margin = 0.0
        self.activity_vanishing: tuple[str, ...] | str = ()
        self.activity_mode: str | None = None
        self.activity_group_bound: ca.SX | None = None

    # -- declarations -------------------------------------------------------------------
    def _fresh(self, name: str, table: dict, what: str) -> None:
        if not name.isidentifier():
            raise ModelError(f"{self.component_name}: {what} name {name!r} is not an identifier")
        if name in table:
            raise ModelError(f"{self.component_name}: {what} {name!r} declared twice")

    def parameter(self, name: str, default: float | None = None, unit: str = "", min: float | None = None,
                  max: float | None = None, positive: bool = False, doc: str = "") -> ca.SX:
        """A per-element parameter; ``positive`` requires > 0, ``min``/``max`` bound it."""
        self._fresh(name, self.parameters, "parameter")
        sym = ca.SX.sym(name)
        self.parameters[name] = Parameter(name, default, unit, min, max, positive, doc, sym)
        return sym

    def _variable(self, name, kind, start, nominal, unit, doc) -> Variable:
        self._fresh(name, self.variables, "variable")
        if nominal <= 0:
            raise ModelError(f"{self.component_name}.{name}: nominal scale must be > 0, got {nominal}")
        var = Variable(name, kind, float(start), float(nominal), unit, doc, ca.SX.sym(name))
        if kind == "dof":
            var.vel = ca.SX.sym("der_" + name)
            var.accel = ca.SX.sym("der2_" + name)
        self.variables[name] = var
        return var

    def dof(self, name: str, mass=None, start: float = 0.0, nominal: float = 1.0, unit: str = "m",
            doc: str = "") -> Variable:
        """A second-order degree of freedom owned by each element; ``mass`` is its diagonal inertia."""
        var = self._variable(name, "dof", start, nominal, unit, doc)
        if mass is not None:
            self.mass_terms.append(([("var", name)], ca.SX(mass)))
        return var

    def state(self, name: str, start: float = 0.0, capacity=1.0, nominal: float = 1.0, unit: str = "",
              doc: str = "") -> Variable:
        """A first-order state: ``capacity * der(x) = sum of rates`` (capacity 1 unless a heat capacity...)."""
        var = self._variable(name, "state", start, nominal, unit, doc)
        self.mass_terms.append(([("var", name)], ca.SX(capacity)))
        return var

    def algebraic(self, name: str, start: float = 0.0, nominal: float = 1.0, unit: str = "", doc: str = "") -> Variable:
        return self._variable(name, "algebraic", start, nominal, unit, doc)

    def mode(self, name: str, start: float = 0.0) -> ca.SX:
        """A discrete state (stick/slip, contact on/off), held constant during a step."""
        self._fresh(name, self.modes, "mode")
        sym = ca.SX.sym(name)
        self.modes[name] = (sym, float(start))
        return sym

    def input(self, name: str, default: float = 0.0, unit: str = "") -> ca.SX:
        """A global, time-varying input shared by name across the system (operating conditions, rim motion)."""
        self._fresh(name, self.inputs, "input")
        sym = ca.SX.sym(name)
        self.inputs[name] = (sym, float(default), unit)
        return sym

    def port(self, name: str, size: int = 1, kind: str = "dof", doc: str = "") -> Port:
        """A connector to ``size`` variables owned elsewhere."""
        self._fresh(name, {**self.ports, **self.exposed}, "port")
        if kind not in KINDS:
            raise ModelError(f"{self.component_name}.{name}: port kind must be one of {KINDS}, got {kind!r}")
        if size < 1:
            raise ModelError(f"{self.component_name}.{name}: port size must be >= 1")
        port = Port(name, kind, size, doc)
        for i in range(size):
            port.syms.append(ca.SX.sym(f"{name}_{i}"))
            if kind == "dof":
                port.vels.append(ca.SX.sym(f"der_{name}_{i}"))
                port.accels.append(ca.SX.sym(f"der2_{name}_{i}"))
        self.ports[name] = port
        return port

    def expose(self, name: str, *variables: Variable) -> None:
        """Make owned variables connectable as port ``name`` (all of one kind)."""
        self._fresh(name, {**self.ports, **self.exposed}, "port")
        kinds = {v.kind for v in variables}
        if len(kinds) != 1:
            raise ModelError(f"{self.component_name}.{name}: an exposed port holds variables of one kind, got {kinds}")
        self.exposed[name] = Exposed(name, kinds.pop(), [v.name for v in variables])

    @property
    def step_size(self) -> ca.SX:
        """The time step h of the step in progress (0 in static solves, initialisation and outputs).

        For element-internal history held in modes, such as a massless tread tip's position on the
        road: updated after each step from the end state, it may use h in closed form.
        """
        return self.coefficients[5]

    # -- equations ----------------------------------------------------------------------
    def _targets(self, target, kind: str) -> list[tuple]:
        if isinstance(target, Variable):
            if target.kind != kind:
                raise ModelError(f"{self.component_name}: {target.name!r} is a {target.kind}, not a {kind}")
            return [("var", target.name)]
        if isinstance(target, Port):
            if target.kind != kind:
                raise ModelError(f"{self.component_name}: port {target.name!r} carries {target.kind} variables, not {kind}")
            return [("port", target.name, i) for i in range(target.size)]
        if isinstance(target, PortEntry):
            if target.port.kind != kind:
                raise ModelError(f"{self.component_name}: port {target.port.name!r} carries {target.port.kind} variables")
            return [("port", target.port.name, target.index)]
        raise ModelError(f"{self.component_name}: cannot attach an equation to {target!r}")

    def _contribute(self, target, expr, kind: str, sign: float) -> None:
        keys = self._targets(target, kind)
        expr = ca.SX(expr)
        if expr.numel() != len(keys):
            raise ModelError(f"{self.component_name}: expression of size {expr.numel()} for {len(keys)} variables")
        for i, key in enumerate(keys):
            self.contributions.append((key, sign * expr[i]))

    def apply(self, target, force) -> None:
        """Apply a generalized force (N, N m) on a dof or a dof port."""
        self._contribute(target, force, "dof", -1.0)

    def apply_at(self, ports, point, force) -> None:
        """Apply ``force`` acting at ``point`` (vectors in one frame) on the dof ports whose positions move the
        point: on each port the generalized force (d point / d q_port)^T force, as ``apply`` with that product.
        Declared this way, the kernel's Jacobian takes the product by the chain rule through the force, J =
        G^T (d force / d x) + (d G^T / d q) force with G = d point / d q, which shares the force's derivative
        across the ports' rows instead of differentiating each row of G^T force on its own."""
        point, force = ca.SX(point), ca.SX(force)
        if point.numel() != force.numel():
            raise ModelError(f"{self.component_name}: apply_at's point has {point.numel()} coordinates, its force "
                             f"{force.numel()}")
        ports = tuple(ports)
        for port in ports:
            if not isinstance(port, Port) or port.kind != "dof":
                raise ModelError(f"{self.component_name}: apply_at acts on dof ports, got {port!r}")
        self.point_forces.append((point, force, ports))

    def der(self, target, rate) -> None:
        """Add a rate (a flux, when several elements feed one state) to a first-order state."""
        self._contribute(target, rate, "state", -1.0)

    def residual(self, target, expr) -> None:
        """Add a term to the algebraic equation of an algebraic variable (sum of terms = 0)."""
        self._contribute(target, expr, "algebraic", 1.0)

    def mass(self, targets, matrix) -> None:
        """A constant (parameter-dependent) mass matrix over dofs: owned variables, ports or entries."""
        keys = []
        for target in targets:
            keys.extend(self._targets(target, "dof"))
        matrix = ca.SX(matrix)
        if matrix.shape != (len(keys), len(keys)):
            raise ModelError(f"{self.component_name}: mass matrix {matrix.shape} for {len(keys)} dofs")
        self.mass_terms.append((keys, matrix))

    def output(self, name: str, expr) -> None:
        self._fresh(name, self.outputs, "output")
        expr = ca.SX(expr)
        if expr.numel() != 1:
            raise ModelError(f"{self.component_name}.{name}: outputs are scalars")
        self.outputs[name] = expr

    def active_when(self, expr, margin: float = 0.0, vanishing: tuple[str, ...] | str = (),
                    active_if: ca.SX | None = None) -> None:
        """Declare that the element contributes nothing (zero residual and Jacobian) unless expr > 0.

        The generated step skips such elements cheaply, e.g. tread blocks far from the road. The
        declaration must be conservative: wherever expr <= 0 the equations must really give zero.
        With a ``margin`` (expr being a distance), elements further than the margin from activity at
        the start of a step are not looked at again during its Newton iterations; the step checks them
        once more at its end and is redone without screening if one came into action.
        ``vanishing`` names the outputs (or "all") that are exactly zero wherever expr <= 0 as well: when
        only global sums are recorded, an inactive element's are then not evaluated.
        ``active_if`` (a symbol returned by mode()): the element is active wherever that mode is > 0.5,
        whatever expr says; the step then reads the mode instead of evaluating expr (a tread block that
        touched the road in the last step).
        """
        if margin < 0:
            raise ModelError(f"{self.component_name}: active_when margin must be >= 0")
        self.activity = ca.SX(expr)
        self.activity_mode = None
        if active_if is not None:
            self.activity_mode = next((name for name, (sym, _) in self.modes.items() if ca.is_equal(sym, active_if)),
                                      None)
            if self.activity_mode is None:
                raise ModelError(f"{self.component_name}: active_when(active_if=...) needs a symbol returned by mode()")
            self.activity = ca.if_else(active_if > 0.5, 1.0, self.activity)
        self.activity_margin = float(margin)
        self.activity_vanishing = vanishing if vanishing == "all" else tuple(vanishing)

    def group_bound(self, expr) -> None:
        """Declare a bound B of the activity for a whole group of elements: wherever B <= 0, the activity
        (active_when's expr) is <= 0 for every element of the array that has the same local variables and
        the same values of the parameters B reads. The step then evaluates B once for such a group
        instead of every element's activity (the blocks of one belt segment far off the road). B may read
        the dofs, states, inputs, parameters and time, but no rates and no modes (an element active by its
        ``active_if`` mode is active whatever B says)."""
        if self.activity is None:
            raise ModelError(f"{self.component_name}: group_bound() needs active_when() first")
        self.activity_group_bound = ca.SX(expr)

    def update(self, mode: ca.SX, expr) -> None:
        """New value of a mode after each accepted step, from the state at the end of the step."""
        for name, (sym, _) in self.modes.items():
            if ca.is_equal(sym, mode):
                self.mode_updates[name] = ca.SX(expr)
                return
        raise ModelError(f"{self.component_name}: update() needs a symbol returned by mode()")


class Component:
    """Base class of element types. Subclasses implement :meth:`define`.

    Keyword arguments of the constructor are structural options (a shape-function count, a
    friction-law variant) that change the equations; numbers that differ per element or per
    tire are parameters, given when the component is added to a system.
    """

    #: display name; defaults to the class name
    type_name: str | None = None

    def __init__(self, **options):
        self.options = options

    @property
    def name(self) -> str:
        return self.type_name or type(self).__name__

    def define(self, e: ElementBuilder) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def build(self) -> ElementBuilder:
        builder = ElementBuilder(self.name)
        self.define(builder)
        return builder

    def structure_key(self) -> tuple:
        """Identifies the generated kernel: same class and options, same code. An option that is an
        object describing itself (a road) counts by its description."""
        def key(value):
            return tuple(sorted(value.describe().items())) if hasattr(value, "describe") else value
        return (type(self).__module__, type(self).__qualname__,
                tuple(sorted((name, key(value)) for name, value in self.options.items())))
