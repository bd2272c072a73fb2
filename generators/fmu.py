"""Export a tire as a co-simulation FMU (FMI 2.0 or 3.0).

The FMU holds the self-contained C of :func:`ftcas.generators.c_model_data.standalone_sources` (kernels,
model data, step driver, sparse LU), a wrapper (``codegen/fmi2_cs.c`` or ``codegen/fmi3_cs.c`` with
the shared ``codegen/fmi/ftcas_fmu_core.h``), a generated ``ftcas_fmu_config.h`` (exposed variables,
start values, instantiation token), the standard FMI headers, and the binary compiled from them.

Variables (value references in ``ftcas_fmu_core.h``):

* inputs (real, continuous): the rim pose (``rim_pos_x/y/z`` in m, ``rim_rot_11 .. rim_rot_33``: the
  rim -> global rotation, row-major), its velocities (``rim_vel_*`` m/s, ``rim_omega_*`` rad/s; the
  accelerations the model also needs are difference quotients of these between communication points),
  ``inflation_pressure`` (Pa), ``road_friction_scale`` (-), ``tread_temperature`` (K), and where the model
  has them ``cold_inflation_pressure`` (Pa), ``cold_temperature``, ``air_temperature`` (K), ``tread_depth``
  (m), with the thermal model ``ambient_temperature`` and ``road_temperature`` (K); start values are the
  tire's defaults: upright at the origin, unloaded, at rest;
* outputs (real): ``force_x/y/z`` (N) and ``moment_x/y/z`` (N m): force and moment of the tire on the rim
  about the rim centre in the global frame; ``contact_force_x/y/z`` (N): road on the tire;
  ``contact_blocks`` (-): tread blocks in contact;
* on soft soil (``--road soil:NAME``) the ground memory (ruts) runs inside the FMU, virgin at
  instantiation and after a reset;
* parameters: ``internal_step`` (s; each communication step is split into equal steps no longer
  than this), ``settle_at_start`` (static equilibrium at the start pose when initialization ends),
  ``road`` (0 = the road compiled in at export; there is no other), ``newton_tolerance`` (the steps'
  Newton tolerance, in each unknown's nominal; settling keeps the one built in).
"""
from __future__ import annotations

import hashlib
import os
import zipfile
from datetime import datetime, timezone
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

from ftcas.codegen import SOURCE_DIR

FMI_DIR = SOURCE_DIR / "fmi"
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
CORE_HEADER = "ftcas_fmu_core.h"
WRAPPER = {2: "fmi2_cs.c", 3: "fmi3_cs.c"}
PLATFORM = {2: "linux64", 3: "x86_64-linux"}
DEFAULT_INTERNAL_STEP = 2e-4

#: FMU input -> (unit or None, description)
INPUTS = {
    **{f"rim_pos_{a}": ("m", f"rim centre, global {a}") for a in "xyz"},
    **{f"rim_rot_{i}{j}": (None, f"rim -> global rotation matrix, row {i}, column {j}") for i in "123" for j in "123"},
    **{f"rim_vel_{a}": ("m/s", f"rim centre velocity, global {a}") for a in "xyz"},
    **{f"rim_omega_{a}": ("rad/s", f"rim angular velocity, global {a}") for a in "xyz"},
    "inflation_pressure": ("Pa", "inflation pressure (gauge)"),
    "road_friction_scale": (None, "scale of the road's friction coefficient"),
    "tread_temperature": ("K", "tread surface temperature (thermal model off)"),
    # the further operating conditions, where the model has them (the thermal ones only with it on)
    "cold_inflation_pressure": ("Pa", "cold fill pressure (gauge); > 0: the pressure follows the gas law"),
    "cold_temperature": ("K", "air temperature at the cold fill"),
    "air_temperature": ("K", "inflation air temperature (thermal model off)"),
    "tread_depth": ("m", "remaining tread depth (< 0: as built; wear model off)"),
    "ambient_temperature": ("K", "ambient air temperature (thermal model)"),
    "road_temperature": ("K", "road surface temperature (thermal model)"),
}
#: FMU output -> (model global output, unit or None, description)
OUTPUTS = {
    "force_x": ("hub_force_x", "N", "force of the tire on the rim, global x"),
    "force_y": ("hub_force_y", "N", "force of the tire on the rim, global y"),
    "force_z": ("hub_force_z", "N", "force of the tire on the rim, global z"),
    "moment_x": ("hub_moment_x", "N.m", "moment of the tire on the rim about the rim centre, global x"),
    "moment_y": ("hub_moment_y", "N.m", "moment of the tire on the rim about the rim centre, global y"),
    "moment_z": ("hub_moment_z", "N.m", "moment of the tire on the rim about the rim centre, global z"),
    "contact_force_x": ("road_force_x", "N", "force of the road on the tire, global x"),
    "contact_force_y": ("road_force_y", "N", "force of the road on the tire, global y"),
    "contact_force_z": ("road_force_z", "N", "force of the road on the tire, global z"),
    "contact_blocks": ("contact_blocks", None, "number of tread blocks touching the road"),
}
#: unit -> SI base-unit exponents
UNITS = {"m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "rad/s": {"rad": 1, "s": -1}, "Pa": {"kg": 1, "m": -1, "s": -2},
         "K": {"K": 1}, "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2}, "s": {"s": 1}}

VR_IN0, VR_OUT0, VR_INTERNAL_STEP, VR_SETTLE, VR_ROAD, VR_NEWTON_TOL = 1, 101, 201, 202, 203, 204


class FmuExportError(ValueError):
    pass


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ") + '"'


def _variables(tire):
    """(FMU inputs [(name, model name, start)], FMU outputs [(name, model output)]) present in the model."""
    flat = tire.flat
    start = tire.inputs()
    inputs = [(n, float(start[flat.input_names.index(n)])) for n in INPUTS if n in flat.input_names]
    outputs = [(n, src) for n, (src, _, _) in OUTPUTS.items() if src in flat.global_output_names]
    missing = [n for n in ("force_x", "force_z") if n not in dict(outputs)]
    if missing:
        raise FmuExportError(f"{tire.name}: the model has no hub force outputs (hub_force_*): nothing to export")
    return inputs, outputs


def _config_header(guid: str, inputs, outputs, road_label: str, internal_step: float) -> str:
    def arr(ctype, name, values):
        return f"static const {ctype} {name}[{max(len(values), 1)}] = {{{', '.join(values) or '0'}}};"
    return "\n".join([
        "/* generated by ftcas: the variables of this FMU (see fmi/ftcas_fmu_core.h) */",
        "#ifndef FTCAS_FMU_CONFIG_H", "#define FTCAS_FMU_CONFIG_H",
        f"#define FTCAS_FMU_GUID {_c_string(guid)}",
        f"#define FTCAS_FMU_ROAD {_c_string(road_label)}",
        f"#define FTCAS_FMU_INTERNAL_STEP {internal_step!r}",
        f"#define FTCAS_FMU_NIN {len(inputs)}",
        f"#define FTCAS_FMU_NOUT {len(outputs)}",
        arr("char* const", "fmu_in_names", [_c_string(n) for n, _ in inputs]),
        arr("double", "fmu_in_start", [repr(v) for _, v in inputs]),
        arr("char* const", "fmu_out_names", [_c_string(src) for _, src in outputs]),
        "#endif", ""])


def fmu_sources(tire, fmi_version: int, road_label: str = "flat",
                internal_step: float = DEFAULT_INTERNAL_STEP) -> tuple[dict[str, str], str]:
    """Every source file of the FMU (name -> text) and its GUID / instantiation token."""
    from ftcas.generators.c_model_data import standalone_sources
    if fmi_version not in (2, 3):
        raise FmuExportError(f"FMI version must be 2 or 3, got {fmi_version!r}")
    inputs, outputs = _variables(tire)
    sources = dict(standalone_sources(tire.flat))
    sources[WRAPPER[fmi_version]] = (SOURCE_DIR / WRAPPER[fmi_version]).read_text()
    for name in (*FMI_HEADERS[fmi_version], CORE_HEADER):
        sources[name] = (FMI_DIR / name).read_text()
    digest = hashlib.sha256()
    for name in sorted(sources):
        digest.update(name.encode() + b"\0" + sources[name].encode() + b"\0")
    digest.update(repr((fmi_version, inputs, outputs, road_label, internal_step)).encode())
    h = digest.hexdigest()
    guid = "{%s-%s-%s-%s-%s}" % (h[:8], h[8:12], h[12:16], h[16:20], h[20:32])
    sources["ftcas_fmu_config.h"] = _config_header(guid, inputs, outputs, road_label, internal_step)
    return sources, guid


# -- modelDescription.xml -------------------------------------------------------------------------
def _unit_definitions(used) -> list[str]:
    lines = ["  <UnitDefinitions>"]
    for unit in sorted(used):
        exps = " ".join(f'{k}="{v}"' for k, v in UNITS[unit].items())
        lines.append(f'    <Unit name="{unit}">\n      <BaseUnit {exps}/>\n    </Unit>')
    lines.append("  </UnitDefinitions>")
    return lines


def model_description(tire, fmi_version: int, model_identifier: str, guid: str, road_label: str,
                      internal_step: float = DEFAULT_INTERNAL_STEP) -> str:
    inputs, outputs = _variables(tire)
    try:
        from importlib.metadata import version
        ftcas_version = version("ftcas")
    except Exception:                  # a tree that is not installed
        ftcas_version = "unknown"
    now = datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    desc = (f"ftcas tire {tire.name} ({tire.params.segments} segments) on road {road_label}: rim pose and velocities "
            "in, forces and moments on the rim out")
    used = {INPUTS[n][0] for n, _ in inputs} | {OUTPUTS[n][1] for n, _ in outputs} | {"s"}
    used.discard(None)
    road_doc = f"road: 0 = the road compiled in at export ({road_label}); no other value is valid"
    head = (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription\n  fmiVersion="{"2.0" if fmi_version == 2 else "3.0"}"\n'
            f'  modelName={quoteattr(tire.name)}\n'
            + (f'  guid="{guid}"\n' if fmi_version == 2 else f'  instantiationToken="{guid}"\n')
            + f'  description={quoteattr(desc)}\n  generationTool="ftcas {escape(str(ftcas_version))}"\n'
            f'  generationDateAndTime="{now}"\n  variableNamingConvention="flat"'
            + ('\n  numberOfEventIndicators="0">' if fmi_version == 2 else ">"))
    lines = [head]
    if fmi_version == 2:
        lines.append(f'  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="true" '
                     'canInterpolateInputs="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" '
                     'canSerializeFMUstate="false" providesDirectionalDerivative="false"/>')
    else:
        lines.append(f'  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="true" '
                     'canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" '
                     'providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false"/>')
    lines += _unit_definitions(used)
    lines.append(f'  <DefaultExperiment startTime="0" stopTime="1" stepSize="{max(internal_step, 1e-3)!r}"/>')
    lines.append("  <ModelVariables>")

    variables = []      # (vr, name, causality, variability, type, start, unit, description, initial)
    if fmi_version == 3:
        variables.append((0, "time", "independent", "continuous", "Real", None, "s", "simulation time", None))
    for k, (name, start) in enumerate(inputs):
        unit, d = INPUTS[name]
        variables.append((VR_IN0 + k, name, "input", "continuous", "Real", repr(start), unit, d, None))
    for k, (name, src) in enumerate(outputs):
        _, unit, d = OUTPUTS[name]
        variables.append((VR_OUT0 + k, name, "output", "continuous", "Real", None, unit, f"{d} ({src})", None))
    variables.append((VR_INTERNAL_STEP, "internal_step", "parameter", "fixed", "Real", repr(internal_step), "s",
                      "largest internal step of the implicit integrator; communication steps are split into "
                      "equal steps no longer than this", "exact"))
    variables.append((VR_SETTLE, "settle_at_start", "parameter", "fixed", "Boolean", "true", None,
                      "static equilibrium at the start pose (inputs at the start, velocities at rest) at the end of "
                      "initialization; false: start from the unloaded, undeformed state", "exact"))
    variables.append((VR_ROAD, "road", "parameter", "fixed", "Integer", "0", None, road_doc, "exact"))
    variables.append((VR_NEWTON_TOL, "newton_tolerance", "parameter", "fixed", "Real", repr(tire.flat.newton.tol), None,
                      "Newton tolerance of the steps, in each unknown's nominal (1 mm for the belt's dofs), in (0, 1); "
                      "settling keeps the one built in. Looser is cheaper: 1e-6 moves the hub forces by well under "
                      "a newton on a passenger tire (ftcas bench tolerance)", "exact"))

    output_index = []
    for index, (vr, name, causality, variability, typ, start, unit, d, initial) in enumerate(variables, start=1):
        if causality == "output":
            output_index.append((index, vr))
        attrs = f'name="{name}" valueReference="{vr}" causality="{causality}" variability="{variability}"'
        if initial:
            attrs += f' initial="{initial}"'
        attrs += f" description={quoteattr(d)}"
        if fmi_version == 2:
            tattrs = ""
            if unit:
                tattrs += f' unit="{unit}"'
            if start is not None:
                tattrs += f' start="{start}"'
            if typ == "Integer":
                tattrs += ' min="0" max="0"'
            lines.append(f"    <ScalarVariable {attrs}>\n      <{typ}{tattrs}/>\n    </ScalarVariable>")
        else:
            tag = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}[typ]
            if unit:
                attrs += f' unit="{unit}"'
            if typ == "Integer":
                attrs += ' min="0" max="0"'
            if start is not None:
                attrs += f' start="{start}"'
            lines.append(f"    <{tag} {attrs}/>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    if fmi_version == 2:
        lines.append("    <Outputs>")
        lines += [f'      <Unknown index="{i}"/>' for i, _ in output_index]
        lines.append("    </Outputs>")
        lines.append("    <InitialUnknowns>")
        lines += [f'      <Unknown index="{i}"/>' for i, _ in output_index]
        lines.append("    </InitialUnknowns>")
    else:
        lines += [f'    <Output valueReference="{vr}"/>' for _, vr in output_index]
        lines += [f'    <InitialUnknown valueReference="{vr}"/>' for _, vr in output_index]
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def _road_label(tire, road_spec: str | None) -> str:
    if road_spec:
        return road_spec
    if tire.road is None:
        return "flat"
    return getattr(tire.road, "spec", None) or type(tire.road).__name__


def export_fmu(tire, path, fmi_version: int = 2, model_identifier: str | None = None, road_spec: str | None = None,
               internal_step: float = DEFAULT_INTERNAL_STEP) -> Path:
    """Write ``tire`` as a co-simulation FMU (FMI ``fmi_version`` 2 or 3) to ``path``; returns the path.

    The binary is compiled with gcc ``-shared -fPIC -std=c99`` and ``$FTCAS_OPT`` (default ``-O3``) through
    the content-hash cache of :func:`ftcas.runtime.build.build_shared`. ``road_spec`` only labels the
    road (the road itself is ``tire.road``, compiled into the tread kernels).
    """
    from ftcas.runtime.build import build_shared
    fmi_version = int(fmi_version)
    model_identifier = model_identifier or tire.name
    if not model_identifier.isidentifier():
        raise FmuExportError(f"model identifier {model_identifier!r} is not a C identifier")
    if not (internal_step > 0):
        raise FmuExportError(f"internal_step must be > 0 s, got {internal_step!r}")
    road_label = _road_label(tire, road_spec)
    sources, guid = fmu_sources(tire, fmi_version, road_label, internal_step)
    build = build_shared(sources, f"fmu{fmi_version}_{model_identifier}")
    xml = model_description(tire, fmi_version, model_identifier, guid, road_label, internal_step)
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise FileNotFoundError(2, "No such directory", str(path.parent))
    partial = path.with_name(path.name + f".{os.getpid()}.partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        for name in sorted(sources):
            z.writestr(f"sources/{name}", sources[name])
        z.write(build.library, f"binaries/{PLATFORM[fmi_version]}/{model_identifier}.so")
    os.replace(partial, path)
    return path
