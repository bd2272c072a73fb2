"""Tread blocks: massless contact elements, sticking or sliding on the road.

Each block sits on the belt between nodes a and b (fraction ``xi`` along the segment, lateral
position ``y``), its base following the belt's displacement, torsion and lateral bending shapes.
The undeformed tip lies ``height`` outside the base along the belt normal. Against the local
road plane (height and normal at the tip) the block is compressed by ``pen`` and pushes with

    F_n = min(max(0, c_n pen + d_n pen'), 2 c_n pen)

(the damping force at most the elastic one, so that F_n starts from zero at touch-down as a real block's
does, instead of jumping to d_n pen': see ``define``) and its tip, whose position on the road is kept
between steps (modes ``tip_x``, ``tip_y``), obeys the massless force balance (FTire's road contact equations)

    sign(v) mu F_n + d (v - v_B) + c (x - x_B) = 0.

Discretised with backward Euler over the step h, the tip velocity has a closed form: with
G = d (v_B - v_road) + c (x_B - x_n - h v_road), a sticking tip pulls with G, in a step up to the adhesion
limit mu(0) F_n (so that its force, like F_n, starts from zero at touch-down and ends at zero at
lift-off), a sliding one with mu F_n G/|G| once |G| > mu F_n. So the tip never becomes a global
unknown: its force is an exact, differentiable function of the belt state, and its Jacobian is condensed
into the belt's. The tip position and the stick/slide state are updated after each accepted step; a tip
starts sliding when |G| exceeds the adhesion limit and sticks again when its slip speed falls below
``stick_speed``.
"""
from __future__ import annotations

import casadi as ca

from ..modeling.smooth import smooth_relu, smooth_step
from .belt import BeltComponent, basis, half_turn, node_position, section_point
from .friction import KINDS, LEVELS, FrictionLaw
from .rim import rim_frame


# the block's outputs that are zero whenever it is inactive (off the road, and not touching in the last step)
VANISHING_OUTPUTS = ("normal_force", "force_x", "force_y", "force_z", "contact", "sliding", "pressure",
                     "friction_power", "moment_x", "moment_y", "moment_z")


def friction_parameter_names() -> list[str]:
    names = [f"mu_{k}_{lvl}" for k in KINDS for lvl in LEVELS]
    return names + [f"{lvl}_ground_pressure" for lvl in LEVELS] + ["max_friction_velocity", "sliding_velocity",
                                                                    "blocking_velocity"]


class TreadBlock(BeltComponent):
    """One tread block. Options: ``shapes``, ``belt_width``, ``free_rim``, ``road`` (a :class:`~ftcas.road.Road`),
    ``thermal`` (surface temperature and heat flow of the thermal model, :mod:`ftcas.tire.thermal`),
    ``wear`` (the block's worn depth a mode, :mod:`ftcas.tire.wear`)."""

    def _contact_geometry(self, e) -> dict:
        """Ports, parameters, base point, normal and road plane of the block (shared by both contact laws)."""
        shapes, road = self.shapes, self.options["road"]
        a, b = e.port("a", 4 + shapes), e.port("b", 4 + shapes)
        # angles enter through their cosines and sines, and the lateral shapes through their values at
        # y: constants per block, computed once when the model is built instead of in every step
        trig = {name: (e.parameter(f"cos_{name}"), e.parameter(f"sin_{name}"))
                for name in ("theta", "theta_a", "theta_b")}
        xi = e.parameter("xi", 0.5, min=0.0, max=1.0, doc="position along the segment")
        y = e.parameter("y", 0.0, unit="m", doc="lateral position on the belt")
        radius = e.parameter("radius", positive=True)
        height = e.parameter("height", unit="m", positive=True, doc="belt line to undeformed tip")
        area = e.parameter("area", unit="m^2", positive=True)
        c_n = e.parameter("normal_stiffness", unit="N/m", positive=True)
        c_n3 = e.parameter("normal_progressivity", 0.0, unit="N/m^3", min=0.0, doc="cubic compression term")
        d_n = e.parameter("normal_damping", 0.0, unit="N s/m", min=0.0)
        c_t = e.parameter("tangential_stiffness", unit="N/m", positive=True)
        d_t = e.parameter("tangential_damping", unit="N s/m", positive=True)
        stick_speed = e.parameter("stick_speed", 0.02, unit="m/s", positive=True)
        fr = {n: e.parameter(n, min=0.0) for n in friction_parameter_names()}
        wlf = (e.parameter("wlf_c1", 0.0, min=0.0, doc="0: friction independent of temperature"),
               e.parameter("wlf_c2", 101.6, unit="K", positive=True),
               e.parameter("wlf_reference_temperature", 293.15, unit="K", positive=True))
        law = _symbolic_law(fr, wlf)
        if self.options.get("thermal"):
            # the block's own surface temperature, from the thermal model (updated after each step); the
            # tread_temperature input stays (the C library's operating conditions set it) but is not used
            e.input("tread_temperature", 293.15, unit="K")
            temperature = e.mode("surface_temperature", 293.15)
        else:
            temperature = e.input("tread_temperature", 293.15, unit="K")
        # tread depth: the rubber above the base. Worn (wear model: a mode of the block) or set at run
        # time (input tread_depth, m; < 0: as built), it shortens the block, and the block's compression
        # and shear stiffness and damping scale with 1 / its rubber height (a rubber block of height H
        # and area A: c = G A / H), its cubic compression term with 1 / H^3
        depth = e.parameter("tread_depth", 0.008, unit="m", min=0.0, doc="skid depth of the new block")
        if self.options.get("wear"):
            worn = e.mode("worn", 0.0)
        else:
            depth_now = e.input("tread_depth", -1.0, unit="m")
            worn = ca.if_else(depth_now < 0, 0.0, ca.fmax(depth - depth_now, 0.0))
        worn = ca.fmin(worn, depth)
        stiffening = height / (height - worn)
        height_new, height = height, height - worn
        c_n, d_n, c_t, d_t = (c * stiffening for c in (c_n, d_n, c_t, d_t))
        c_n3 = c_n3 * stiffening ** 3
        h = e.step_size
        rim = rim_frame(e, self.free_rim)
        t = e.time

        # base point and normal of the block, rim frame, from the belt dofs interpolated along the segment
        qa, qb = a.q, b.q
        q = (1 - xi) * qa + xi * qb
        e_t, e_y, e_r = basis(None, trig["theta"])
        # cross-section contour (ftcas.tire.cross_section; 0, 1, 0 on a flat car tread): the base lies
        # contour_drop below the crown line, turns with the torsion as a rigid cross-section about that line
        # (exactly: the camber thrust is of second order in the angles, and a linear turn widens the section
        # by y beta^2 / 2, which on a cambered tire moves the loaded low-side blocks to the lean side as the
        # belt twists flat in the patch), the lateral bending shapes move it along the turned contour normal,
        # and its normal is turned by the contour angle
        drop = e.parameter("contour_drop", 0.0, unit="m", doc="base below the belt crown line (round tread)")
        c_phi = e.parameter("cos_contour", 1.0, doc="cosine of the contour normal's angle to the radial")
        s_phi = e.parameter("sin_contour", 0.0, doc="its sine (> 0 on y > 0)")
        bends = [q[4 + k] * e.parameter(f"psi_{k + 1}", doc="lateral shape k at the block") for k in range(shapes)]
        radial, lateral = section_point(q[2], q[1], q[3], y, drop, c_phi, s_phi, bends)
        r_base = (radius + radial - drop) * e_r + q[0] * e_t + lateral * e_y
        # the block stands on the deformed belt: normal to the chord of its segment (flat in the
        # contact patch, so a sticking tip moves with its base), tilted by the belt's torsion
        chord = node_position(qb, None, radius, trig["theta_b"]) - node_position(qa, None, radius, trig["theta_a"])
        n_plane = ca.cross(ca.vertcat(chord[0], 0, chord[2]), ca.DM([0, 1, 0]))
        n_plane = n_plane / ca.norm_2(n_plane)
        # the tread layer's tip lever turns by half the belt torsion: the road holds the tip face flat while
        # the base turns with the belt, and a squat block between a face turned by beta and a held one
        # shears by beta / 2 (Timoshenko clamped-clamped, shear-dominated; the thin-layer result too), its
        # base taking the moment F h / 2 of a tip force F (the road's pressure couple on the top face the
        # other half). On a cambered tire the belt twists flat on the road inside the patch, and this shear
        # pushes away from the lean side: about +0.15 F_z per rad on the passenger tire, against the tread's
        # vertical-compression thrust, -(k_t / k_n) F_z tan(gamma) (-0.375 F_z per rad there)
        c_half, s_half = half_turn(q[3])
        n_base = ((c_phi * c_half + s_phi * s_half) * n_plane
                  + (s_phi * c_half - c_phi * s_half) * e_y)
        dofs = ca.vertcat(qa, qb)
        rates = ca.vertcat(a.v, b.v)
        r_dot = ca.jtimes(r_base, dofs, rates)
        p_base = rim.position + rim.to_global(r_base)
        v_base = rim.velocity + rim.to_global(r_dot + ca.cross(rim.omega, r_base))
        normal = rim.to_global(n_base)
        p_tip0 = p_base + height * normal

        plane = road.local_plane(p_tip0, t, e)
        Hx, Hy, v_road, fscale, n_z = plane.slope_x, plane.slope_y, plane.velocity, plane.friction, plane.n_z
        n_road, pen = plane.normal, plane.penetration
        pen_rate = (Hx * v_base[0] + Hy * v_base[1] - v_base[2] + v_road[2]) * n_z
        return dict(a=a, b=b, c_n=c_n, c_n3=c_n3, d_n=d_n, c_t=c_t, d_t=d_t, stick_speed=stick_speed, area=area,
                    law=law, temperature=temperature, h=h, rim=rim, height=height, dofs=dofs, rates=rates,
                    r_base=r_base, n_base=n_base, p_base=p_base, v_base=v_base, p_tip0=p_tip0, Hx=Hx, Hy=Hy,
                    v_road=v_road, fscale=fscale, n_road=n_road, pen=pen, gap=plane.gap, pen_rate=pen_rate,
                    depth=depth, worn=worn, height_new=height_new, stiffening=stiffening, trig=trig, radius=radius)

    def _segment_bound(self, e, g: dict, road):
        """B: the road's highest point near the rim less a lower bound of every tip's height over the blocks of one segment
        (nodes a and b); B <= 0 proves them all off the road. A tip is the crown point at its (xi, theta)
        plus the cross-section's turned offset (at most sqrt(y^2 + drop^2)), the bending shapes' push along the
        unit contour normal (at most max |a_k| max |psi_k|) and its height along the unit block normal
        (parameter ``segment_reach``: the segment's largest sqrt(y^2 + drop^2) + height). The crown point's
        global height: rim z + (radius + w) g(theta) + u h(theta) + v (R e_y)_z, g and h the rotation's third
        row on unit vectors (|g|, |h| <= |row|, 1 for a rotation), w between the two nodes' values, g(theta) on
        the segment at least the smaller end value less |row| segment_angle^2 / 8 (its second derivative is -g:
        the linear interpolation's error bound). Offsets count with |row| in the vertical, or, where that is
        less, along the section's turned axes apart: the base's offset from the crown point is
        (y sin beta - drop cos beta) e_r + (y cos beta + drop sin beta) e_y (section_point), with |sin beta| <=
        |beta| <= the nodes' largest |beta| (interpolated between them), so its height is at least
        -(Y beta + D) |row| - (Y + D beta) |(R e_y)_z| for Y, D the segment's largest |y|, |drop|: on a tire
        upright on the road the shoulders' 80 mm of lateral offset then count with beta instead of 1."""
        a, b, rim, radius = g["a"], g["b"], g["rim"], g["radius"]
        reach = e.parameter("segment_reach", 1.0, unit="m", min=0.0,
                            doc="largest sqrt(y^2 + contour_drop^2) + height of the segment's blocks")
        angle = e.parameter("segment_angle", 1.0, positive=True, doc="angle between the segment's nodes")
        # the rotation's third row: a unit vector for a proper rotation, its length taken as it comes
        row = ca.norm_2(rim.rotation[2, :])
        g_low = ca.fmin(rim.vertical(basis(None, g["trig"]["theta_a"])[2]),
                        rim.vertical(basis(None, g["trig"]["theta_b"])[2])) - row * angle ** 2 / 8
        w_low, w_high = ca.fmin(a.q[2], b.q[2]), ca.fmax(a.q[2], b.q[2])
        # (radius + w) g over w in [w_low, w_high] and g in [g_low, |row|]: bilinear, least at a corner
        corners = [(radius + w) * gg for w in (w_low, w_high) for gg in (g_low, row)]
        crown = ca.fmin(ca.fmin(corners[0], corners[1]), ca.fmin(corners[2], corners[3]))
        largest = lambda i: ca.fmax(ca.fabs(a.q[i]), ca.fabs(b.q[i]))     # noqa: E731
        bends = sum(largest(4 + k) * e.parameter(f"segment_psi_max_{k + 1}", 1.0, min=0.0,
                                                 doc=f"largest |psi_{k + 1}| of the segment's blocks")
                    for k in range(self.shapes))
        lateral_z = ca.fabs(rim.vertical([0, 1, 0]))                # |(R e_y)_z|: sin(camber) and the like
        y_max = e.parameter("segment_y_max", 1.0, unit="m", min=0.0, doc="largest |y| of the segment's blocks")
        drop_max = e.parameter("segment_drop_max", 1.0, unit="m", min=0.0, doc="their largest |contour_drop|")
        height_max = e.parameter("segment_height_max", 1.0, unit="m", min=0.0, doc="their largest height")
        beta = ca.fmin(largest(3), 1.0)
        any_direction = row * (reach + bends)
        section_axes = row * (y_max * beta + drop_max + height_max + bends) + (y_max + drop_max * beta) * lateral_z
        lowest = (rim.position[2] + crown - row * largest(0) - largest(1) * lateral_z
                  - ca.fmin(any_direction, section_axes))
        # the road's top within the tips' reach from the rim centre: a tip is the crown point (radius + w) e_r +
        # u e_t + v e_y (no longer than radius + |w| + |u| + |v|) plus its offsets
        extent = radius + ca.fmax(ca.fabs(w_low), ca.fabs(w_high)) + largest(0) + largest(1) + reach + bends
        return rim.road_top(road, extent) - lowest

    def _apply_road_force(self, e, g: dict, f_n, f_tip):
        """Road on block: normal push, and the tip's pull back along the road. The block is a lever
        standing on its segment: the force acts at the undeformed tip, so the belt also takes the
        block's moment (through the chord normal) and the contact forces keep their lever arm."""
        force = f_n * g["n_road"] - ca.vertcat(f_tip, g["Hx"] * f_tip[0] + g["Hy"] * f_tip[1])
        f_rim = g["rim"].to_rim(force)
        r_tip0 = g["r_base"] + g["height"] * g["n_base"]
        e.apply_at((g["a"], g["b"]), r_tip0, f_rim)
        return force

    def _contact_outputs(self, e, g: dict, force, f_n, contact, sliding, friction_power):
        e.output("normal_force", f_n)
        e.output("force_x", force[0])
        e.output("force_y", force[1])
        e.output("force_z", force[2])
        e.output("contact", contact)
        e.output("sliding", sliding)
        e.output("pressure", f_n / g["area"])
        e.output("friction_power", friction_power)
        e.output("x", g["p_tip0"][0])
        e.output("y", g["p_tip0"][1])
        lever = g["p_tip0"] - g["rim"].position
        moment = ca.cross(lever, force)
        for i, axis in enumerate("xyz"):
            e.output(f"moment_{axis}", moment[i])

    def define(self, e) -> None:
        g = self._contact_geometry(e)
        a, b, c_n, c_n3, d_n, c_t, d_t = (g[k] for k in ("a", "b", "c_n", "c_n3", "d_n", "c_t", "d_t"))
        law, temperature, h, rim, height = (g[k] for k in ("law", "temperature", "h", "rim", "height"))
        dofs, rates, n_base, v_base, p_tip0 = (g[k] for k in ("dofs", "rates", "n_base", "v_base", "p_tip0"))
        v_road, fscale, pen, pen_rate, stick_speed = (g[k] for k in ("v_road", "fscale", "pen", "pen_rate",
                                                                    "stick_speed"))
        tip_kept = ca.vertcat(e.mode("tip_x", 0.0), e.mode("tip_y", 0.0))
        tip = tip_kept
        sliding = e.mode("sliding", 0.0)
        slip_prev = e.mode("slip_speed", 0.0)
        in_contact_prev = e.mode("contact", 0.0)
        contact = pen > 0
        # out of contact a block applies no force: skip it; more than 5 mm off the road at the start of
        # a step, it is not looked at again until the step's end
        thermal, wear = self.options.get("thermal"), self.options.get("wear")
        # the friction power of the last accepted step, with the stick/slide state that step used: outputs
        # are evaluated after the modes' update, where the power of the new state would misreport a step in
        # which the block switched (under stick-slip by some 30 %); the thermal model's heat source too
        kept_power = e.mode("step_friction_power", 0.0)
        # a block that touched in the last step is looked at in this one (its kept friction power returns to 0,
        # and with the thermal model that step's heat feeds the tread)
        # (the outputs but the tip's position vanish too: a block off the road and not touching in the
        # last step has no force, and its kept friction power was reset with its contact mode)
        # (the activity is the tip's vertical gap, the penetration's sign without the road normal's scale: the
        # check evaluated some 800 times a step (standard set) then needs no slopes, square root or division;
        # rolling standard 227 -> 214 us a step, rt 80.9 -> 79.4, the same bits; seventeenth session)
        e.active_when(g["gap"], margin=5e-3, vanishing=VANISHING_OUTPUTS, active_if=in_contact_prev)
        # option segment_bound (ftcas.tire.assembly.add_tread gives it with the per-segment parameters): screen
        # a far segment's blocks with one bound, on roads that declare their highest point
        road = self.options["road"]
        if self.options.get("segment_bound") and road.max_height() is not None:
            e.group_bound(self._segment_bound(e, g, road))
        # Kelvin-Voigt with the damping force limited to the elastic one: a plain c pen + d pen' jumps to d pen'
        # the instant a block touches (Hunt & Crossley's objection to it), and that jump at blocks entering
        # the patch made Newton stall between touching and not (on the benchmark 44-130 halved steps a
        # second on a flat road, a fifth of its LU factorisations). The limit acts only while
        # pen' > (c_n / d_n) pen: at the tread's d/c = 0.1 ms and 0.3 m/s, the first 30 um of compression
        f_elastic = c_n * pen + c_n3 * pen ** 3
        f_n = ca.if_else(contact, ca.fmin(ca.fmax(f_elastic + d_n * pen_rate, 0.0), 2 * f_elastic), 0.0)

        x_base = p_tip0[:2]
        v_rel = v_base[:2] - v_road[:2]
        # a block touching down in this step starts from where its undeformed tip was at the step's
        # start, so out-of-contact blocks need no history update (the step may skip them)
        n_dot = ca.cross(rim.omega, n_base) + ca.jtimes(n_base, dofs, rates)
        v_tip0 = v_base + height * rim.to_global(n_dot)
        tip = ca.if_else(in_contact_prev > 0.5, tip, x_base - h * v_tip0[:2])
        G = d_t * v_rel + c_t * (x_base - tip - h * v_road[:2])
        g_norm = ca.sqrt(ca.sumsqr(G) + 1e-18)
        pressure = f_n / g["area"]
        mu = law(slip_prev, pressure, temperature) * fscale
        limit = mu * f_n
        f_slide = G / g_norm * ca.fmin(g_norm, limit)
        # in a step, a sticking tip's force is bounded by the adhesion limit too (its kept slip speed is 0, so
        # `limit` is mu(0) F_n). Unbounded, a block touching down jumped from no force to G and one lifting off
        # from G to none (with the contraction-estimate stop of ftcas_step.c that ran the uniformity rig's 1 ms
        # steps into a state no halving got past). A block held at the limit starts sliding at the step's end,
        # as before. Static solves (h = 0: tips cannot slide) keep the unbounded pull, so a static load path,
        # the stiffness rigs and their sensitivities are what they were
        f_tip = ca.if_else(contact, ca.if_else(ca.logic_or(sliding > 0.5, h > 0), f_slide, G), ca.SX.zeros(2))
        slip = ca.if_else(sliding > 0.5, ca.fmax(g_norm - limit, 0.0) / (d_t + c_t * h), 0.0) * G / g_norm

        force = self._apply_road_force(e, g, f_n, f_tip)

        # after the step: advance the tip, switch stick/slide
        new_tip = ca.if_else(contact, tip + h * (v_road[:2] + slip), tip_kept)
        adhesion = law(0.0, pressure, temperature) * fscale * f_n
        slip_speed = ca.norm_2(slip)
        new_sliding = ca.if_else(contact, ca.if_else(sliding > 0.5, ca.if_else(slip_speed < stick_speed, 0.0, 1.0),
                                                     # a hair of margin: a tip that just stopped
                                                     # sliding holds exactly mu F_n and must not chatter
                                                     ca.if_else(g_norm > adhesion * (1 + 1e-4), 1.0, 0.0)),
                                 0.0)
        e.update(tip_kept[0], new_tip[0])
        e.update(tip_kept[1], new_tip[1])
        e.update(sliding, new_sliding)
        e.update(slip_prev, ca.if_else(new_sliding > 0.5, ca.fmax(slip_speed, 0.0), 0.0))
        e.update(in_contact_prev, ca.if_else(contact, 1.0, 0.0))

        power = ca.dot(f_tip, slip)
        e.update(kept_power, ca.if_else(contact, power, 0.0))
        self._contact_outputs(e, g, force, f_n, ca.if_else(contact, 1.0, 0.0), ca.if_else(contact, sliding, 0.0),
                              kept_power)
        if thermal:
            from .thermal import tread_block_thermal
            tread_block_thermal(e, g, kept_power, power, contact, bool(wear))
        if wear:
            from .wear import tread_block_wear
            tread_block_wear(e, g, power, contact)


class SmoothTreadBlock(TreadBlock):
    """The tread block with its non-smooth parts replaced, for gradient-based optimisation only.

    Same geometry, road plane, stiffness and friction curve as :class:`TreadBlock`, but

    * the normal force is rounded at touch-down: F_n = smooth_relu(c_n pen + c_n3 pen^3 + d_n pen',
      c_n eps) * smooth_step(pen, eps), eps = 0.1 mm, so a block has no force switch;
    * the tip has no history: regularised Coulomb friction F_t = mu(|v|, p, T) F_n v / sqrt(|v|^2 +
      v_s^2) against the base's slip velocity v, v_s = ``creep_speed`` (0.3 m/s). Sticking becomes a
      viscous creep (mu F_n / v_s per block; a free-rolling tire then slips by a few cm/s), which keeps
      the rolling tire's vertical dynamics while making every force a smooth function of the state;
      a much smaller v_s makes the creep so stiff that Newton steps of milliseconds fail.

    No modes, no step-size dependence, no activity screening (skipping far blocks, measured, makes
    the simulated trajectory differ from its linearisation by 0.3 %): the model is an ordinary smooth
    DAE, and an optimal control found with it is replayed in the full model (``ftcas.ocp``).
    """
    pen_eps = 1e-4
    creep_speed = 0.3

    def define(self, e) -> None:
        g = self._contact_geometry(e)
        pen, pen_rate, v_base, v_road = g["pen"], g["pen_rate"], g["v_base"], g["v_road"]
        eps = self.pen_eps
        f_raw = g["c_n"] * pen + g["c_n3"] * pen ** 3 + g["d_n"] * pen_rate
        f_n = smooth_relu(f_raw, g["c_n"] * eps) * smooth_step(pen, eps)
        v_rel = v_base[:2] - v_road[:2]
        speed = ca.sqrt(ca.sumsqr(v_rel) + 1e-12)
        mu = g["law"](speed, f_n / g["area"], g["temperature"]) * g["fscale"]
        f_tip = mu * f_n * v_rel / ca.sqrt(ca.sumsqr(v_rel) + self.creep_speed ** 2)
        force = self._apply_road_force(e, g, f_n, f_tip)
        self._contact_outputs(e, g, force, f_n, smooth_step(pen, eps), ca.SX(0), ca.dot(f_tip, v_rel))


def _symbolic_law(fr: dict, wlf):
    """mu(v, p, T) from per-block friction parameters (symbols), the same curve as FrictionLaw."""
    class _Law(FrictionLaw):
        def __post_init__(self):   # values are symbols: checked where they are read
            pass

    mu = {k: tuple(fr[f"mu_{k}_{lvl}"] for lvl in LEVELS) for k in KINDS}
    pressures = tuple(fr[f"{lvl}_ground_pressure"] for lvl in LEVELS)
    velocities = (fr["max_friction_velocity"], fr["sliding_velocity"], fr["blocking_velocity"])
    c1, c2, t_ref = wlf
    return _Law(mu, pressures, velocities, wlf_c1=c1, wlf_c2=c2, reference_temperature=t_ref,
                temperature_sensitive=True)
