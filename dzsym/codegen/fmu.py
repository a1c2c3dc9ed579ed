"""An FMI 2.0 co-simulation FMU of a law's controller, built from its generated C with the machine's C compiler.

The FMU is the controller as it runs sampled (:mod:`dzsym.simulate.sampled`): at each communication
point ``t_k`` it reads the measured plant states (inputs), gives the command ``v`` (an output, a
direct function of the inputs, its own states and the time, the reference being the law's function of
time), and ``fmi2DoStep(t_k, h)`` advances its own states (the observer's and the estimates', also
outputs) by forward Euler over ``h``, each projected estimate clipped onto its set. Its parameters are
the design values the laws read (fixed: set before initialisation), with the case's values as
starts, and the start of each of its states (``<state>_start``). Where the law's runtime monitor can
be built (:mod:`dzsym.codegen.monitor`), it runs at each communication point on the sample the
controller reads, before the step: the outputs ``monitor_failed`` (the condition that failed at this
sample, numbered from 1 in the order the variable's description lists; 0 when none did) and
``monitor_alarm`` (the first condition that ever failed, latched; 0 while none has).

Its parts:

* ``modelDescription.xml``;
* ``binaries/<platform>/<id>.so``: the wrapper (:data:`WRAPPER`, written for dzsym, against the FMI 2.0
  headers that fmpy ships) compiled with two CasADi Functions generated to C, ``<id>_command``
  ``(t, y, xi, q) -> v`` and ``<id>_update`` ``(t, y, xi, q, h) -> xi_next``;
* ``sources/``: that C, for reading and rebuilding on another platform.

Only the platform of this machine's compiler is built (``linux64`` here).
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import casadi

from dzsym import __version__
from dzsym.codegen.build import (
    COMPILER_FLAGS,
    CompilerNotFound,
    compile_shared_library,
    find_c_compiler,
    write_c,
)
from dzsym.codegen.config import DEFAULT_CONFIG, CodegenConfig, function_name
from dzsym.codegen.functions import loop_functions
from dzsym.codegen.interface import controller_interface
from dzsym.codegen.monitor import monitor_functions
from dzsym.codegen.to_casadi import CasadiTranslator
from dzsym.errors import CodegenError, ModelError

__all__ = ["FmuVariable", "fmi_headers", "fmu_platform", "write_fmu"]

#: The FMI 2.0 headers' files, from the ``c-code`` folder fmpy ships.
HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")


def fmi_headers() -> Path:
    """The folder of the FMI 2.0 headers: fmpy's ``c-code``.

    Raises
    ------
    CodegenError
        When fmpy is not installed (``pip install fmpy``) or its folder lacks a header.
    """
    try:
        import fmpy
    except ImportError:
        raise CodegenError("--fmu needs the FMI 2.0 headers that fmpy ships: pip install fmpy") from None
    folder = Path(fmpy.__file__).parent / "c-code"
    missing = [h for h in HEADERS if not (folder / h).is_file()]
    if missing:
        raise CodegenError(f"fmpy {fmpy.__version__} at {folder} lacks the FMI 2.0 headers {missing}")
    return folder


def fmu_platform() -> str:
    """FMI 2.0's name of this machine's platform (``linux64``, ``darwin64``, ``win64``)."""
    system = {"linux": "linux", "darwin": "darwin", "win32": "win"}.get(sys.platform)
    if system is None:
        raise CodegenError(f"no FMI 2.0 platform name for {sys.platform!r}")
    return f"{system}{64 if sys.maxsize > 2**32 else 32}"


@dataclass(frozen=True)
class FmuVariable:
    """One scalar variable of the FMU: name, value reference, causality, variability, start, description."""

    name: str
    reference: int
    causality: str
    variability: str
    start: float | None
    description: str


def _controller_functions(loop, interface):
    """``<id>_command(t, y, xi, q) -> v`` and ``<id>_update(t, y, xi, q, h) -> xi_next`` of the controller."""
    functions = loop_functions(loop)
    t, h = casadi.SX.sym("t"), casadi.SX.sym("h")
    y = casadi.SX.sym("y", len(interface.measured))
    xi = casadi.SX.sym("xi", len(interface.controller))
    q = casadi.SX.sym("q", len(interface.parameters))
    # The loop's full state and parameters with what the controller does not read at 0: its laws do
    # not read them (controller_interface read them off the laws), so the value is never used.
    x = [casadi.SX(0)] * len(loop.states)
    for j, i in enumerate(interface.measured):
        x[i] = y[j]
    for j, i in enumerate(interface.controller):
        x[i] = xi[j]
    p = [casadi.SX(0)] * len(loop.parameters)
    for j, i in enumerate(interface.parameters):
        p[i] = q[j]
    x, p = casadi.vertcat(*x), casadi.vertcat(*p)
    v = functions.controller(t, x, p)
    rates = [f(t, x, p) for f in (functions.observer, functions.adaptation) if f is not None]
    step = xi + h * casadi.vertcat(*rates) if rates else xi
    entries = casadi.vertsplit(step) if rates else []
    translator = CasadiTranslator({loop.parameters[i]: q[j] for j, i in enumerate(interface.parameters)})
    for state, (lower, upper) in loop.projection.items():
        j = interface.controller.index(loop.state_index(str(state)))
        entries[j] = casadi.fmin(translator.translate(upper), casadi.fmax(translator.translate(lower), entries[j]))
    xi_next = casadi.vertcat(*entries) if entries else casadi.SX(0, 1)
    identifier = function_name(loop.name, "fmu")
    command = casadi.Function(f"{identifier}_command", [t, y, xi, q], [casadi.cse(v)], ["t", "y", "xi", "q"], ["v"])
    update = casadi.Function(f"{identifier}_update", [t, y, xi, q, h], [casadi.cse(xi_next)],
                             ["t", "y", "xi", "q", "h"], ["xi_next"])
    return identifier, command, update


def _variables(loop, interface, monitor=None) -> list:
    names = interface.names(loop)
    values = loop.parameter_vector()
    starts = dict(zip(map(str, loop.states), loop.initial_state))
    rows, reference = [], 0

    def add(name, causality, variability, start, description):
        nonlocal reference
        rows.append(FmuVariable(name, reference, causality, variability, start, description))
        reference += 1

    for name in names["measured"]:
        add(name, "input", "continuous", float(starts[name]), "measured plant state")
    for i, name in zip(interface.parameters, names["parameters"]):
        add(name, "parameter", "fixed", float(values[i]), "design value")
    for name in names["controller"]:
        add(f"{name}_start", "parameter", "fixed", float(starts[name]), f"the start of {name}")
    add("v", "output", "continuous", None, "the command (the dead zone's input)")
    for name in names["controller"]:
        add(name, "output", "discrete", None, "the controller's state (observer or estimate)")
    if monitor is not None:
        listed = ", ".join(f"{k} {c}" for k, c in enumerate(monitor.conditions, start=1))
        add("monitor_failed", "output", "discrete", None,
            f"the runtime monitor at this sample: the first failed condition (0: none); {listed}")
        add("monitor_alarm", "output", "discrete", None,
            "the runtime monitor's first alarm, latched: the condition that failed first (0: none yet)")
    return rows


def _model_description(loop, identifier, variables, guid, step) -> str:
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(identifier)} guid="{guid}"',
             f'  description={quoteattr(f"The controller of {loop.name}, sampled: command and update laws (dzsym)")}',
             f'  generationTool={quoteattr(f"dzsym {__version__} (CasADi {casadi.__version__})")}',
             '  variableNamingConvention="flat" numberOfEventIndicators="0">',
             (f'  <CoSimulation modelIdentifier={quoteattr(identifier)} canHandleVariableCommunicationStepSize="true"'
              ' canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>'),
             f'  <DefaultExperiment startTime="0" stepSize="{step!r}"/>',
             "  <ModelVariables>"]
    for v in variables:
        initial = ' initial="calculated"' if v.causality == "output" else ""
        start = f' start="{v.start!r}"' if v.start is not None else ""
        lines.append(f"    <!-- {v.reference + 1} -->")
        lines.append(f"    <ScalarVariable name={quoteattr(v.name)} valueReference=\"{v.reference}\" "
                     f"causality=\"{v.causality}\" variability=\"{v.variability}\"{initial} "
                     f"description={quoteattr(v.description)}><Real{start}/></ScalarVariable>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    outputs = [v for v in variables if v.causality == "output"]
    inputs = " ".join(str(v.reference + 1) for v in variables if v.causality == "input")
    lines.append("    <Outputs>")
    for v in outputs:  # the command reads the inputs directly; the states only through the steps before
        depends = f' dependencies="{inputs}"' if v.name == "v" else ' dependencies=""'
        lines.append(f'      <Unknown index="{v.reference + 1}"{depends}/>')
    lines.append("    </Outputs>")
    lines.append("    <InitialUnknowns>")
    for v in outputs:
        lines.append(f'      <Unknown index="{v.reference + 1}"/>')
    lines.append("    </InitialUnknowns>")
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def write_fmu(case, directory, *, config: CodegenConfig = DEFAULT_CONFIG, step: float | None = None) -> Path:
    """Write ``<directory>/<id>.fmu`` for ``case``'s controller (``<id>`` = ``<law>_fmu``), atomically.

    Parameters
    ----------
    case : Case
    directory : path-like
    config : CodegenConfig, keyword-only
        The CodeGenerator options (double precision: FMI 2.0's ``fmi2Real`` is a double).
    step : float, optional, keyword-only
        The default experiment's step; the case's ``Horizons(dt=...)`` by default.

    Returns
    -------
    Path
        The FMU.

    Raises
    ------
    CodegenError
        Without fmpy's headers, without a C compiler, or when the compiler fails.
    """
    if config.precision != "double":
        raise CodegenError("--fmu builds double precision only (FMI 2.0's fmi2Real is a double): drop --precision")
    loop = case.require_loop("exported")
    if loop.multi_input:
        raise CodegenError(f"case {case.name!r} has {len(loop.channels)} input channels; --fmu exports "
                           "a single-input controller")
    interface = controller_interface(loop)
    identifier, command, update = _controller_functions(loop, interface)
    try:
        monitor = monitor_functions(case)
    except ModelError:  # no monitor for this law (a true parameter without a range): the FMU without one
        monitor = None
    variables = _variables(loop, interface, monitor)
    headers = fmi_headers()
    compiler = find_c_compiler()
    if compiler is None:
        raise CompilerNotFound("no C compiler found (looked at $CC, then cc, gcc, clang on PATH): an FMU is built C")
    step = step if step is not None else (case.horizons.dt if case.horizons is not None else 1e-3)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=directory, prefix=f".{identifier}-") as scratch:
        scratch = Path(scratch)
        watched = (monitor.start, monitor.step) if monitor is not None else ()
        c_file, h_file = write_c([command, update, *watched], identifier, scratch / "sources", config=config)
        guid = "{" + _guid(c_file.read_bytes()) + "}"
        counts = {"N_Y": len(interface.measured), "N_Q": len(interface.parameters),
                  "N_X": len(interface.controller), "N_VARS": len(variables),
                  "HAS_MONITOR": int(monitor is not None),
                  "N_MEM": max(1, monitor.step.numel_in(0)) if monitor is not None else 1,
                  "N_COND": len(monitor.conditions) if monitor is not None else 1}
        parts = (("COMMAND", command), ("UPDATE", update), *((("MSTART", monitor.start), ("MSTEP", monitor.step))
                                                            if monitor is not None else ()))
        sizes = {f"{kind}_{name}": max(1, int(getattr(f, f"sz_{name}")()))
                 for kind, f in parts for name in ("arg", "res", "iw", "w")}
        wrapper = scratch / "sources" / "fmu.c"
        wrapper.write_text(_wrapper_text(identifier, guid, counts, sizes, variables,
                                         monitor.step.name() if monitor is not None else "none"))
        binary = scratch / "binaries" / fmu_platform() / f"{identifier}{_library_suffix()}"
        built = compile_shared_library(wrapper, scratch / "build" / binary.name, compiler=compiler,
                                       flags=(*COMPILER_FLAGS, f"-I{headers}", f"-I{c_file.parent}"))
        binary.parent.mkdir(parents=True)
        shutil.copyfile(built, binary)
        (scratch / "modelDescription.xml").write_text(_model_description(loop, identifier, variables, guid, step))
        partial = scratch / f"{identifier}.fmu.partial"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            for path in (scratch / "modelDescription.xml", binary, c_file, h_file, wrapper):
                info = zipfile.ZipInfo(path.relative_to(scratch).as_posix(), date_time=(2000, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                archive.writestr(info, path.read_bytes())
        target = directory / f"{identifier}.fmu"
        os.replace(partial, target)
    return target


def _library_suffix() -> str:
    return {"darwin": ".dylib", "win32": ".dll"}.get(sys.platform, ".so")


def _guid(data: bytes) -> str:
    digest = hashlib.sha256(data + platform.machine().encode()).hexdigest()
    return f"{digest[:8]}-{digest[8:12]}-{digest[12:16]}-{digest[16:20]}-{digest[20:32]}"


def _wrapper_text(identifier: str, guid: str, counts: dict, sizes: dict, variables, monitor: str) -> str:
    defines = "\n".join(f"#define {k} {v}" for k, v in {**counts, **sizes}.items())
    # the start values of the description, which the FMU itself must take on instantiation (outputs: 0)
    starts = ", ".join(repr(float(v.start)) if v.start is not None else "0.0" for v in variables)
    return (WRAPPER.replace("@DEFINES@", defines).replace("@ID@", identifier).replace("@GUID@", guid)
            .replace("@STARTS@", starts).replace("@MONITOR@", monitor))


#: The FMI 2.0 co-simulation wrapper around ``@ID@_command`` and ``@ID@_update`` (filled in by
#: :func:`write_fmu`). Value references: inputs, design values, state starts, ``v``, the states, the
#: monitor's two outputs (where there is a monitor: ``@MONITOR@`` and ``@MONITOR@_start`` in the C).
WRAPPER = r"""/* FMI 2.0 co-simulation wrapper of @ID@, written by dzsym (dzsym.codegen.fmu). DO NOT EDIT. */
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"
#include "@ID@.c"

@DEFINES@
#define VR_Y 0
#define VR_Q (VR_Y + N_Y)
#define VR_X0 (VR_Q + N_Q)
#define VR_V (VR_X0 + N_X)
#define VR_X (VR_V + 1)
#define VR_M (VR_X + N_X)
#define GUID "@GUID@"

static const double START[N_VARS] = {@STARTS@};

typedef struct {
  fmi2CallbackFunctions functions;
  char name[256];
  fmi2Boolean logging;
  double time;
  double values[N_VARS];
  int initialized;
  int watching;
  double memory[N_MEM];
} Instance;

static void say(Instance* c, fmi2Status status, const char* message) {
  if (c->functions.logger != NULL && (c->logging || status != fmi2OK))
    c->functions.logger(c->functions.componentEnvironment, c->name, status, "dzsym", "%s", message);
}

static fmi2Status command(Instance* c, double* v) {
  const casadi_real* arg[COMMAND_arg];
  casadi_real* res[COMMAND_res];
  casadi_int iw[COMMAND_iw];
  casadi_real w[COMMAND_w];
  double t = c->time;
  arg[0] = &t; arg[1] = c->values + VR_Y; arg[2] = c->values + VR_X; arg[3] = c->values + VR_Q;
  res[0] = v;
  if (@ID@_command(arg, res, iw, w, 0) != 0) { say(c, fmi2Error, "the command failed"); return fmi2Error; }
  return fmi2OK;
}

static fmi2Status update(Instance* c, double h) {
  const casadi_real* arg[UPDATE_arg];
  casadi_real* res[UPDATE_res];
  casadi_int iw[UPDATE_iw];
  casadi_real w[UPDATE_w];
  double next[N_X + 1];
  double t = c->time;
  arg[0] = &t; arg[1] = c->values + VR_Y; arg[2] = c->values + VR_X; arg[3] = c->values + VR_Q; arg[4] = &h;
  res[0] = next;
  if (N_X > 0 && @ID@_update(arg, res, iw, w, 0) != 0) { say(c, fmi2Error, "the update failed"); return fmi2Error; }
  memcpy(c->values + VR_X, next, sizeof(double) * N_X);
  return fmi2OK;
}

#if HAS_MONITOR
/* The runtime monitor on the sample at c->time (inputs, states and the command there): its memory starts at
   the first sample; each later one gives the first failed condition (0: none), latched in monitor_alarm. */
static fmi2Status watch(Instance* c) {
  double v, t = c->time, failed = 0;
  if (command(c, &v) != fmi2OK) return fmi2Error;
  if (!c->watching) {
    const casadi_real* arg[MSTART_arg];
    casadi_real* res[MSTART_res];
    casadi_int iw[MSTART_iw];
    casadi_real w[MSTART_w];
    arg[0] = &t; arg[1] = c->values + VR_Y; arg[2] = c->values + VR_X; arg[3] = c->values + VR_Q; arg[4] = &v;
    res[0] = c->memory;
    if (@MONITOR@_start(arg, res, iw, w, 0) != 0) { say(c, fmi2Error, "the monitor failed"); return fmi2Error; }
    c->watching = 1;
  } else {
    const casadi_real* arg[MSTEP_arg];
    casadi_real* res[MSTEP_res];
    casadi_int iw[MSTEP_iw];
    casadi_real w[MSTEP_w];
    double next[N_MEM], margin[N_COND];
    arg[0] = c->memory; arg[1] = &t; arg[2] = c->values + VR_Y; arg[3] = c->values + VR_X;
    arg[4] = c->values + VR_Q; arg[5] = &v;
    res[0] = next; res[1] = margin; res[2] = &failed;
    if (@MONITOR@(arg, res, iw, w, 0) != 0) { say(c, fmi2Error, "the monitor failed"); return fmi2Error; }
    memcpy(c->memory, next, sizeof(double) * N_MEM);
  }
  c->values[VR_M] = failed;
  if (failed > 0 && c->values[VR_M + 1] == 0) c->values[VR_M + 1] = failed;
  return fmi2OK;
}
#endif

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
  (void) n; (void) categories;
  ((Instance*) c)->logging = on;
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions* functions, fmi2Boolean visible, fmi2Boolean logging) {
  Instance* c;
  (void) location; (void) visible;
  if (functions == NULL || type != fmi2CoSimulation || guid == NULL || strcmp(guid, GUID) != 0) return NULL;
  c = (Instance*) calloc(1, sizeof(Instance));
  if (c == NULL) return NULL;
  c->functions = *functions;
  memcpy(c->values, START, sizeof(START));
  strncpy(c->name, name != NULL ? name : "@ID@", sizeof(c->name) - 1);
  c->logging = logging;
  return (fmi2Component) c;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean has_tolerance, fmi2Real tolerance, fmi2Real start,
                               fmi2Boolean has_stop, fmi2Real stop) {
  (void) has_tolerance; (void) tolerance; (void) has_stop; (void) stop;
  ((Instance*) c)->time = start;
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void) c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Instance* i = (Instance*) c;
  memcpy(i->values + VR_X, i->values + VR_X0, sizeof(double) * N_X);  /* the states start at their starts */
  i->initialized = 1;
  return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void) c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
  Instance* i = (Instance*) c;
  i->time = 0; i->initialized = 0; i->watching = 0;
  memcpy(i->values, START, sizeof(START));
  return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
  Instance* i = (Instance*) c;
  size_t k;
  for (k = 0; k < n; k++) {
    if (vr[k] >= N_VARS) { say(i, fmi2Error, "unknown value reference"); return fmi2Error; }
    if (vr[k] == VR_V) {
      if (!i->initialized) memcpy(i->values + VR_X, i->values + VR_X0, sizeof(double) * N_X);
      if (command(i, &value[k]) != fmi2OK) return fmi2Error;
    } else if (vr[k] >= VR_X && !i->initialized) {
      value[k] = i->values[VR_X0 + (vr[k] - VR_X)];
    } else {
      value[k] = i->values[vr[k]];
    }
  }
  return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
  Instance* i = (Instance*) c;
  size_t k;
  for (k = 0; k < n; k++) {
    if (vr[k] >= VR_V) { say(i, fmi2Error, "an output cannot be set"); return fmi2Error; }
    if (vr[k] >= VR_Y + N_Y && i->initialized) { say(i, fmi2Error, "a fixed parameter is set only before initialisation"); return fmi2Error; }
    i->values[vr[k]] = value[k];
  }
  return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
  Instance* i = (Instance*) c;
  (void) no_prior;
  if (h < 0) { say(i, fmi2Error, "a negative step"); return fmi2Error; }
  i->time = t;
#if HAS_MONITOR
  if (watch(i) != fmi2OK) return fmi2Error;
#endif
  if (update(i, h) != fmi2OK) return fmi2Error;
  i->time = t + h;
  return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void) c; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
  (void) c; (void) s; *value = fmi2OK; return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  Instance* i = (Instance*) c;
  if (s == fmi2LastSuccessfulTime) { *value = i->time; return fmi2OK; }
  return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
  (void) c; (void) s; (void) value; return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  (void) c; (void) s; (void) value; return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
  (void) c; (void) s; (void) value; return fmi2Discard;
}

/* No Integer, Boolean or String variables, no FMU state, no derivatives: refused, as the description says. */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
  (void) c; (void) vr; (void) value; return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
  (void) c; (void) vr; (void) value; return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
  (void) c; (void) vr; (void) value; return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
  (void) c; (void) vr; (void) value; return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
  (void) c; (void) vr; (void) value; return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
  (void) c; (void) vr; (void) value; return n == 0 ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) { (void) c; (void) state; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) { (void) c; (void) state; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state) { (void) c; (void) state; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size) {
  (void) c; (void) state; (void) size; return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
  (void) c; (void) state; (void) bytes; (void) size; return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate* state) {
  (void) c; (void) bytes; (void) size; (void) state; return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t n_unknown,
                                        const fmi2ValueReference known[], size_t n_known, const fmi2Real dv_known[],
                                        fmi2Real dv_unknown[]) {
  (void) c; (void) unknown; (void) n_unknown; (void) known; (void) n_known; (void) dv_known; (void) dv_unknown;
  return fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  (void) c; (void) vr; (void) n; (void) order; (void) value; return fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
  (void) c; (void) vr; (void) n; (void) order; (void) value; return fmi2Error;
}
"""
