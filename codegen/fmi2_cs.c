/* ftcas FMI 2.0 co-simulation wrapper of a generated tire model (C99).
 *
 * The model, its start values and the exposed variables come from the generated ftcas_model_data.c
 * and ftcas_fmu_config.h; the logic shared with the FMI 3 wrapper is in fmi/ftcas_fmu_core.h.
 * Unsupported optional features (FMU state, derivatives) exist as functions returning fmi2Error.
 */
#include "fmi2Functions.h"
#include "ftcas_fmu_core.h"

typedef struct {
  fmu_core* core;
  fmi2CallbackFunctions cb;
  char name[128];
  int logging;
} fmi2_fmu;

static void fmi2_log(void* owner, int status, const char* category, const char* message) {
  fmi2_fmu* f = (fmi2_fmu*)owner;
  if (!f || !f->cb.logger) return;
  if (status == FMU_OK && !f->logging) return;
  f->cb.logger(f->cb.componentEnvironment, f->name, (fmi2Status)status, category, message);
}

static fmi2Status fmi2_report(fmi2_fmu* f, const char* message) {
  fmi2_log(f, FMU_ERROR, "logStatusError", message);
  return fmi2Error;
}

#define FMU(c) ((fmi2_fmu*)(c))
#define CHECK(c)             \
  do {                       \
    if (!(c)) return fmi2Error; \
  } while (0)

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
  CHECK(c);
  FMU(c)->logging = loggingOn ? 1 : 0;
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
  fmi2_fmu* f = (fmi2_fmu*)calloc(1, sizeof(fmi2_fmu));
  if (!f) return NULL;
  if (functions) f->cb = *functions;
  snprintf(f->name, sizeof f->name, "%s", instanceName ? instanceName : "ftcas");
  f->logging = loggingOn ? 1 : 0;
  if (fmuType != fmi2CoSimulation) {
    fmi2_report(f, "this FMU supports co-simulation only");
    free(f);
    return NULL;
  }
  if (!fmuGUID || strcmp(fmuGUID, FTCAS_FMU_GUID) != 0) {
    fmi2_report(f, "GUID does not match this FMU's binary (modelDescription.xml and binary of different exports?)");
    free(f);
    return NULL;
  }
  f->core = fmu_core_new(fmi2_log, f);
  if (!f->core) {
    free(f);
    return NULL;
  }
  return f;
}

void fmi2FreeInstance(fmi2Component c) {
  if (!c) return;
  fmu_core_free(FMU(c)->core);
  free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  CHECK(c);
  FMU(c)->core->t = startTime;
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  CHECK(c);
  return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  CHECK(c);
  return fmu_core_initialize(FMU(c)->core) ? fmi2Error : fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
  CHECK(c);
  return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
  CHECK(c);
  fmu_core_defaults(FMU(c)->core);
  return fmi2OK;
}

/* -- getters and setters ------------------------------------------------------------------ */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  CHECK(c);
  for (size_t i = 0; i < nvr; ++i)
    if (fmu_get_real(FMU(c)->core, vr[i], &value[i])) return fmi2_report(FMU(c), "fmi2GetReal: unknown value reference");
  return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
  CHECK(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (vr[i] != FMU_VR_ROAD) return fmi2_report(FMU(c), "fmi2GetInteger: unknown value reference");
    value[i] = FMU(c)->core->road;
  }
  return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
  CHECK(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (vr[i] != FMU_VR_SETTLE) return fmi2_report(FMU(c), "fmi2GetBoolean: unknown value reference");
    value[i] = FMU(c)->core->settle ? fmi2True : fmi2False;
  }
  return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
  CHECK(c);
  return nvr ? fmi2_report(FMU(c), "fmi2GetString: this FMU has no string variables") : fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  CHECK(c);
  for (size_t i = 0; i < nvr; ++i)
    if (fmu_set_real(FMU(c)->core, vr[i], value[i]))
      return fmi2_report(FMU(c), "fmi2SetReal: unknown or (after initialization) fixed value reference");
  return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
  CHECK(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (vr[i] != FMU_VR_ROAD || FMU(c)->core->initialized)
      return fmi2_report(FMU(c), "fmi2SetInteger: unknown or (after initialization) fixed value reference");
    FMU(c)->core->road = value[i];
  }
  return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
  CHECK(c);
  for (size_t i = 0; i < nvr; ++i) {
    if (vr[i] != FMU_VR_SETTLE || FMU(c)->core->initialized)
      return fmi2_report(FMU(c), "fmi2SetBoolean: unknown or (after initialization) fixed value reference");
    FMU(c)->core->settle = value[i] ? 1 : 0;
  }
  return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
  CHECK(c);
  return nvr ? fmi2_report(FMU(c), "fmi2SetString: this FMU has no string variables") : fmi2OK;
}

/* -- unsupported optional features ---------------------------------------------------------- */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
  return c ? fmi2_report(FMU(c), "getting the FMU state is not supported") : fmi2Error;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
  return c ? fmi2_report(FMU(c), "setting the FMU state is not supported") : fmi2Error;
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
  return c ? fmi2_report(FMU(c), "FMU states are not supported") : fmi2Error;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
  return c ? fmi2_report(FMU(c), "FMU states are not supported") : fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
  return c ? fmi2_report(FMU(c), "FMU states are not supported") : fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate* FMUstate) {
  return c ? fmi2_report(FMU(c), "FMU states are not supported") : fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
  return c ? fmi2_report(FMU(c), "directional derivatives are not supported") : fmi2Error;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  return c ? fmi2_report(FMU(c), "input derivatives are not supported") : fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
  return c ? fmi2_report(FMU(c), "output derivatives are not supported") : fmi2Error;
}

/* -- co-simulation ----------------------------------------------------------------------------- */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  CHECK(c);
  return fmu_core_step(FMU(c)->core, currentCommunicationPoint, communicationStepSize) ? fmi2Error : fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
  return c ? fmi2_report(FMU(c), "fmi2DoStep runs synchronously: nothing to cancel") : fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
  CHECK(c);
  if (s != fmi2DoStepStatus) return fmi2Discard;
  *value = FMU(c)->core->failed ? fmi2Error : fmi2OK;
  return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  CHECK(c);
  if (s != fmi2LastSuccessfulTime) return fmi2Discard;
  *value = FMU(c)->core->t;
  return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
  return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  if (!c) return fmi2Error;
  if (s != fmi2Terminated) return fmi2Discard;
  *value = fmi2False;
  return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
  return fmi2Discard;
}
