/* ftcas FMI 3.0 co-simulation wrapper of a generated tire model (C99).
 *
 * The model, its start values and the exposed variables come from the generated ftcas_model_data.c
 * and ftcas_fmu_config.h; the logic shared with the FMI 2 wrapper is in fmi/ftcas_fmu_core.h.
 * Every function of fmi3Functions.h exists: those of model exchange, scheduled execution, clocks,
 * FMU states and derivatives return fmi3Error.
 */
#include "fmi3Functions.h"
#include "ftcas_fmu_core.h"

typedef struct {
  fmu_core* core;
  fmi3InstanceEnvironment env;
  fmi3LogMessageCallback logger;
  int logging;
  int in_config;
} fmi3_fmu;

static void fmi3_log(void* owner, int status, const char* category, const char* message) {
  fmi3_fmu* f = (fmi3_fmu*)owner;
  if (!f || !f->logger) return;
  if (status == FMU_OK && !f->logging) return;
  f->logger(f->env, (fmi3Status)status, category, message);
}

static fmi3Status fmi3_report(fmi3Instance c, const char* message) {
  if (c) fmi3_log(c, FMU_ERROR, "logStatusError", message);
  return fmi3Error;
}

#define FMU(c) ((fmi3_fmu*)(c))
#define CORE(c) (FMU(c)->core)
#define CHECK(c)                \
  do {                          \
    if (!(c)) return fmi3Error; \
  } while (0)
#define UNSUPPORTED(what) return fmi3_report(instance, what " is not supported by this FMU")

const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
  CHECK(instance);
  FMU(instance)->logging = loggingOn ? 1 : 0;
  return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
  if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
  return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
  if (!instantiationToken || strcmp(instantiationToken, FTCAS_FMU_GUID) != 0) {
    if (logMessage)
      logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                 "instantiation token does not match this FMU's binary");
    return NULL;
  }
  if (eventModeUsed) {
    if (logMessage)
      logMessage(instanceEnvironment, fmi3Error, "logStatusError", "event mode is not supported by this FMU");
    return NULL;
  }
  fmi3_fmu* f = (fmi3_fmu*)calloc(1, sizeof(fmi3_fmu));
  if (!f) return NULL;
  f->env = instanceEnvironment;
  f->logger = logMessage;
  f->logging = loggingOn ? 1 : 0;
  f->core = fmu_core_new(fmi3_log, f);
  if (!f->core) {
    free(f);
    return NULL;
  }
  return f;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
  if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports co-simulation only");
  return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) {
  if (!instance) return;
  fmu_core_free(CORE(instance));
  free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
  CHECK(instance);
  CORE(instance)->t = startTime;
  return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
  CHECK(instance);
  return fmu_core_initialize(CORE(instance)) ? fmi3Error : fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { UNSUPPORTED("event mode"); }

fmi3Status fmi3Terminate(fmi3Instance instance) {
  CHECK(instance);
  return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
  CHECK(instance);
  fmu_core_defaults(CORE(instance));
  return fmi3OK;
}

/* -- getters and setters ------------------------------------------------------------------ */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
  CHECK(instance);
  if (nValues < nValueReferences) return fmi3_report(instance, "fmi3GetFloat64: too few values");
  for (size_t i = 0; i < nValueReferences; ++i)
    if (fmu_get_real(CORE(instance), valueReferences[i], &values[i]))
      return fmi3_report(instance, "fmi3GetFloat64: unknown value reference");
  return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
  CHECK(instance);
  if (nValues < nValueReferences) return fmi3_report(instance, "fmi3SetFloat64: too few values");
  for (size_t i = 0; i < nValueReferences; ++i)
    if (fmu_set_real(CORE(instance), valueReferences[i], values[i]))
      return fmi3_report(instance, "fmi3SetFloat64: unknown or (after initialization) fixed value reference");
  return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues) {
  CHECK(instance);
  for (size_t i = 0; i < nValueReferences; ++i) {
    if (valueReferences[i] != FMU_VR_ROAD) return fmi3_report(instance, "fmi3GetInt32: unknown value reference");
    values[i] = CORE(instance)->road;
  }
  return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues) {
  CHECK(instance);
  for (size_t i = 0; i < nValueReferences; ++i) {
    if (valueReferences[i] != FMU_VR_ROAD || CORE(instance)->initialized)
      return fmi3_report(instance, "fmi3SetInt32: unknown or (after initialization) fixed value reference");
    CORE(instance)->road = values[i];
  }
  return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Boolean values[], size_t nValues) {
  CHECK(instance);
  for (size_t i = 0; i < nValueReferences; ++i) {
    if (valueReferences[i] != FMU_VR_SETTLE) return fmi3_report(instance, "fmi3GetBoolean: unknown value reference");
    values[i] = CORE(instance)->settle ? fmi3True : fmi3False;
  }
  return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Boolean values[], size_t nValues) {
  CHECK(instance);
  for (size_t i = 0; i < nValueReferences; ++i) {
    if (valueReferences[i] != FMU_VR_SETTLE || CORE(instance)->initialized)
      return fmi3_report(instance, "fmi3SetBoolean: unknown or (after initialization) fixed value reference");
    CORE(instance)->settle = values[i] ? 1 : 0;
  }
  return fmi3OK;
}

/* types this FMU has no variables of: any non-empty access is an error */
#define NO_VARIABLES(fn, type, qual)                                                                          \
  fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                qual type values[], size_t nValues) {                                                        \
    CHECK(instance);                                                                                         \
    return nValueReferences ? fmi3_report(instance, #fn ": this FMU has no such variables") : fmi3OK;       \
  }
NO_VARIABLES(fmi3GetFloat32, fmi3Float32, )
NO_VARIABLES(fmi3GetInt8, fmi3Int8, )
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, )
NO_VARIABLES(fmi3GetInt16, fmi3Int16, )
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, )
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, )
NO_VARIABLES(fmi3GetInt64, fmi3Int64, )
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, )
NO_VARIABLES(fmi3GetString, fmi3String, )
NO_VARIABLES(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLES(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLES(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLES(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLES(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLES(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLES(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLES(fmi3SetUInt64, fmi3UInt64, const)
NO_VARIABLES(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
  CHECK(instance);
  return nValueReferences ? fmi3_report(instance, "fmi3GetBinary: this FMU has no binary variables") : fmi3OK;
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
  CHECK(instance);
  return nValueReferences ? fmi3_report(instance, "fmi3SetBinary: this FMU has no binary variables") : fmi3OK;
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[]) { UNSUPPORTED("clocks"); }

/* -- unsupported optional features ---------------------------------------------------------- */
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t* nDependencies) { UNSUPPORTED("variable dependencies"); }
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies) { UNSUPPORTED("variable dependencies"); }
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState* FMUState) { UNSUPPORTED("getting the FMU state"); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) { UNSUPPORTED("setting the FMU state"); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState* FMUState) { UNSUPPORTED("FMU state"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t* size) {
  UNSUPPORTED("FMU state");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) { UNSUPPORTED("FMU state"); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState* FMUState) { UNSUPPORTED("FMU state"); }
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
  UNSUPPORTED("directional derivatives");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
  UNSUPPORTED("adjoint derivatives");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { UNSUPPORTED("configuration mode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { UNSUPPORTED("configuration mode"); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[]) {
  UNSUPPORTED("clocks");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[]) { UNSUPPORTED("clocks"); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { UNSUPPORTED("event mode"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate,
                                    fmi3Boolean* terminateSimulation, fmi3Boolean* nominalsOfContinuousStatesChanged,
                                    fmi3Boolean* valuesOfContinuousStatesChanged, fmi3Boolean* nextEventTimeDefined,
                                    fmi3Float64* nextEventTime) { UNSUPPORTED("event mode"); }

/* model exchange: not provided */
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { UNSUPPORTED("model exchange"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean* enterEventMode, fmi3Boolean* terminateSimulation) {
  UNSUPPORTED("model exchange");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { UNSUPPORTED("model exchange"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) { UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) { UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
  UNSUPPORTED("model exchange");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
  UNSUPPORTED("model exchange");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates) { UNSUPPORTED("model exchange"); }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t* nEventIndicators) {
  UNSUPPORTED("model exchange");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t* nContinuousStates) {
  UNSUPPORTED("model exchange");
}

/* -- co-simulation ----------------------------------------------------------------------------- */
fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
  CHECK(instance);
  return fmi3OK;
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues) { UNSUPPORTED("output derivatives"); }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* eventHandlingNeeded,
                      fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
  CHECK(instance);
  int st = fmu_core_step(CORE(instance), currentCommunicationPoint, communicationStepSize);
  if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
  if (terminateSimulation) *terminateSimulation = fmi3False;
  if (earlyReturn) *earlyReturn = fmi3False;
  if (lastSuccessfulTime) *lastSuccessfulTime = CORE(instance)->t;
  return st ? fmi3Error : fmi3OK;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime) { UNSUPPORTED("scheduled execution"); }
