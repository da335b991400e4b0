/*
 * pcosim native FMU framework, FMI 3.0 side: FMI 3.0 co-simulation over the FMI 2.0 framework
 * (fmi2_cs.c) of the same native FMU. One shared library is built from fmi2_cs.c, this file, the
 * model glue file and the model's C core (fmus/native_build_fmi3.py): every FMI 3.0 call becomes
 * the FMI 2.0 call of fmi2_cs.c with the same value references, so the FMI 3.0 FMU computes
 * what the FMI 2.0 one does, bit for bit.
 *
 *   - types: Real = Float64, Integer = Int32, Boolean, String (scalars; nValues must equal
 *     nValueReferences); the independent variable `time` has the value reference n_vars
 *     (one past the table) and reads the instance's time;
 *   - instantiation: co-simulation only, without event mode (eventModeUsed = true is refused
 *     with a message) and without early return; the FMI 3.0 resource path is given to
 *     fmi2_cs.c as it is (a plain path is kept as given there);
 *   - fmi3DoStep: fmi2DoStep; eventHandlingNeeded, terminateSimulation and earlyReturn are
 *     always false, lastSuccessfulTime is the end of the step (its start if not taken);
 *   - FMU states, serialised states: those of fmi2_cs.c;
 *   - fmi3GetDirectionalDerivative: fmi2GetDirectionalDerivative (the step Jacobian) if the
 *     model gives it;
 *   - every other function (Model Exchange, Scheduled Execution, event mode, clocks, the other
 *     numeric types, Binary, adjoint derivatives, configuration mode) answers fmi3Error with a message
 *     naming it.
 *
 * Messages: fmi2_cs.c formats them with every '%' escaped for an FMI 2.0 host's printf-style
 * logger; the logger here formats them back and hands the text to fmi3LogMessageCallback.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"
#include "fmi2_cs.h"

#define TIME_VR ((fmi3ValueReference)PCFMU_MODEL.n_vars)

typedef struct {
    fmi2Component c;               /* the FMI 2.0 instance (a pcfmu_instance) */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    fmi2CallbackFunctions cb;      /* given to fmi2Instantiate: this logger, calloc, free */
} fmi3_inst;

static void log3(fmi3_inst *w, fmi3Status status, const char *category, const char *fmt, ...)
{
    if (!w || !w->log) return;
    char msg[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    w->log(w->env, status, category, msg);
}

/* fmi2_cs.c's messages: a printf format with every '%' escaped (no arguments) */
static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                    fmi2String category, fmi2String message, ...)
{
    fmi3_inst *w = (fmi3_inst *)env;
    if (!w || !w->log || !message) return;
    char msg[2048];
    va_list ap;
    va_start(ap, message);
    vsnprintf(msg, sizeof msg, message, ap);
    va_end(ap);
    w->log(w->env, (fmi3Status)status, category ? category : "", msg);
}

static void *calloc2(size_t n, size_t size) { return calloc(n, size); }

static fmi3Status unsupported(fmi3Instance instance, const char *call)
{
    log3((fmi3_inst *)instance, fmi3Error, "logStatusError", "%s: not supported by this FMU "
         "(FMI 3.0 co-simulation without event mode; Float64, Int32, Boolean, String scalars)",
         call);
    return fmi3Error;
}

static int scalars(fmi3_inst *w, const char *call, size_t nvr, size_t nvalues)
{
    if (nvr == nvalues) return 1;
    log3(w, fmi3Error, "logStatusError", "%s: %zu values for %zu value references (this FMU "
         "has scalar variables only)", call, nvalues, nvr);
    return 0;
}

#define W ((fmi3_inst *)instance)
#define CHECK(call)                                                                            \
    do {                                                                                       \
        if (!instance) return fmi3Error;                                                       \
        if (!scalars(W, call, nValueReferences, nValues)) return fmi3Error;                    \
    } while (0)

/* -- common functions ------------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    if (!instance) return fmi3Error;
    return (fmi3Status)fmi2SetDebugLogging(W->c, loggingOn, nCategories, categories);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    fmi3_inst *w = calloc(1, sizeof *w);
    if (!w) return NULL;
    w->env = instanceEnvironment;
    w->log = logMessage;
    if (eventModeUsed) {
        log3(w, fmi3Error, "logStatusError", "fmi3InstantiateCoSimulation: event mode is not "
             "supported by FMU '%s' (eventModeUsed must be false)", PCFMU_MODEL.identifier);
        free(w);
        return NULL;
    }
    w->cb.logger = logger2;
    w->cb.allocateMemory = calloc2;
    w->cb.freeMemory = free;
    w->cb.componentEnvironment = w;
    w->c = fmi2Instantiate(instanceName, fmi2CoSimulation, instantiationToken, resourcePath,
                           &w->cb, visible, loggingOn);
    if (!w->c) {
        free(w);
        return NULL;
    }
    return w;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    if (!instance) return;
    fmi2FreeInstance(W->c);
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    if (!instance) return fmi3Error;
    fmi2Status st = fmi2SetupExperiment(W->c, toleranceDefined, tolerance, startTime,
                                        stopTimeDefined, stopTime);
    if (st > fmi2Warning) return (fmi3Status)st;
    return (fmi3Status)fmi2EnterInitializationMode(W->c);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return instance ? (fmi3Status)fmi2ExitInitializationMode(W->c) : fmi3Error;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    return instance ? (fmi3Status)fmi2Terminate(W->c) : fmi3Error;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    return instance ? (fmi3Status)fmi2Reset(W->c) : fmi3Error;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode");   /* only after event mode */
}

/* -- values ----------------------------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    CHECK("fmi3GetFloat64");
    for (size_t i = 0; i < nValueReferences; ++i)
        if (valueReferences[i] == TIME_VR) {   /* the independent variable: one at a time */
            fmi3Status worst = fmi3OK;
            for (size_t j = 0; j < nValueReferences; ++j) {
                fmi2Status st = fmi2OK;
                if (valueReferences[j] == TIME_VR)
                    values[j] = ((pcfmu_instance *)W->c)->t;
                else
                    st = fmi2GetReal(W->c, &valueReferences[j], 1, &values[j]);
                if ((fmi3Status)st > worst) worst = (fmi3Status)st;
            }
            return worst;
        }
    return (fmi3Status)fmi2GetReal(W->c, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    CHECK("fmi3SetFloat64");
    return (fmi3Status)fmi2SetReal(W->c, valueReferences, nValueReferences, values);
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int32 values[], size_t nValues)
{
    CHECK("fmi3GetInt32");
    return (fmi3Status)fmi2GetInteger(W->c, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int32 values[], size_t nValues)
{
    CHECK("fmi3SetInt32");
    return (fmi3Status)fmi2SetInteger(W->c, valueReferences, nValueReferences, values);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues)
{
    CHECK("fmi3GetBoolean");
    for (size_t i = 0; i < nValueReferences; ++i) {   /* fmi2Boolean is an int */
        fmi2Boolean b = fmi2False;
        fmi2Status st = fmi2GetBoolean(W->c, &valueReferences[i], 1, &b);
        if (st > fmi2Warning) return (fmi3Status)st;
        values[i] = b != fmi2False;
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues)
{
    CHECK("fmi3SetBoolean");
    for (size_t i = 0; i < nValueReferences; ++i) {
        fmi2Boolean b = values[i] ? fmi2True : fmi2False;
        fmi2Status st = fmi2SetBoolean(W->c, &valueReferences[i], 1, &b);
        if (st > fmi2Warning) return (fmi3Status)st;
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3String values[], size_t nValues)
{
    CHECK("fmi3GetString");
    return (fmi3Status)fmi2GetString(W->c, valueReferences, nValueReferences, values);
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3String values[], size_t nValues)
{
    CHECK("fmi3SetString");
    return (fmi3Status)fmi2SetString(W->c, valueReferences, nValueReferences, values);
}

/* -- FMU states ------------------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return instance ? (fmi3Status)fmi2GetFMUstate(W->c, FMUState) : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    return instance ? (fmi3Status)fmi2SetFMUstate(W->c, FMUState) : fmi3Error;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    return instance ? (fmi3Status)fmi2FreeFMUstate(W->c, FMUState) : fmi3Error;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size)
{
    return instance ? (fmi3Status)fmi2SerializedFMUstateSize(W->c, FMUState, size) : fmi3Error;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    if (!instance) return fmi3Error;
    return (fmi3Status)fmi2SerializeFMUstate(W->c, FMUState, (fmi2Byte *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    if (!instance) return fmi3Error;
    return (fmi3Status)fmi2DeSerializeFMUstate(W->c, (const fmi2Byte *)serializedState, size,
                                               FMUState);
}

/* -- stepping --------------------------------------------------------------------------------- */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    if (!instance) return fmi3Error;
    fmi2Status st = fmi2DoStep(W->c, currentCommunicationPoint, communicationStepSize,
                               noSetFMUStatePriorToCurrentPoint);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime)
        *lastSuccessfulTime = st <= fmi2Warning
            ? currentCommunicationPoint + communicationStepSize : currentCommunicationPoint;
    return (fmi3Status)st;
}

/* -- everything else: fmi3Error, named ---------------------------------------------------- */

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
    fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
    fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage)
{
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
    fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    return NULL;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterEventMode");
}

fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float32 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetFloat32");
}

fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                       size_t nValueReferences, fmi3Int8 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetInt8");
}

fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3UInt8 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetUInt8");
}

fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int16 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetInt16");
}

fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3UInt16 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetUInt16");
}

fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3UInt32 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetUInt32");
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Int64 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetInt64");
}

fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, fmi3UInt64 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetUInt64");
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    return unsupported(instance, "fmi3GetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    return unsupported(instance, "fmi3GetClock");
}

fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float32 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetFloat32");
}

fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                       size_t nValueReferences, const fmi3Int8 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetInt8");
}

fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3UInt8 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetUInt8");
}

fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int16 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetInt16");
}

fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3UInt16 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetUInt16");
}

fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3UInt32 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetUInt32");
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Int64 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetInt64");
}

fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const fmi3UInt64 values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetUInt64");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    return unsupported(instance, "fmi3SetBinary");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    return unsupported(instance, "fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
    fmi3ValueReference valueReference, size_t* nDependencies)
{
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    return unsupported(instance, "fmi3GetVariableDependencies");
}

/* The step Jacobian of fmi2GetDirectionalDerivative (fmus/README.md "Step Jacobian"): scalar
 * variables, so nSeed = nKnowns and nSensitivity = nUnknowns. */
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    if (!instance) return fmi3Error;
    if (!PCFMU_MODEL.directional_derivative)
        return unsupported(instance, "fmi3GetDirectionalDerivative");
    if (nSeed != nKnowns || nSensitivity != nUnknowns) {
        log3(W, fmi3Error, "logStatusError", "fmi3GetDirectionalDerivative: nSeed = %zu for %zu "
             "knowns, nSensitivity = %zu for %zu unknowns (scalar variables: they must be "
             "equal)", nSeed, nKnowns, nSensitivity, nUnknowns);
        return fmi3Error;
    }
    for (size_t k = 0; k < nUnknowns + nKnowns; ++k)
        if ((k < nUnknowns ? unknowns[k] : knowns[k - nUnknowns]) == TIME_VR) {
            log3(W, fmi3Error, "logStatusError", "fmi3GetDirectionalDerivative: 'time' (value "
                 "reference %u) is not an input or output of the step Jacobian", TIME_VR);
            return fmi3Error;
        }
    return (fmi3Status)fmi2GetDirectionalDerivative(W->c, unknowns, nUnknowns, knowns, nKnowns,
                                                    seed, sensitivity);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    return unsupported(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    return unsupported(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    return unsupported(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[])
{
    return unsupported(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{
    return unsupported(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance,
                                  const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[])
{
    return unsupported(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance,
                                   const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    return unsupported(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[])
{
    return unsupported(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{
    return unsupported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate,
                                    fmi3Boolean* terminateSimulation,
                                    fmi3Boolean* nominalsOfContinuousStatesChanged,
                                    fmi3Boolean* valuesOfContinuousStatesChanged,
                                    fmi3Boolean* nextEventTimeDefined, fmi3Float64* nextEventTime)
{
    return unsupported(instance, "fmi3UpdateDiscreteStates");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterContinuousTimeMode");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean* enterEventMode,
                                       fmi3Boolean* terminateSimulation)
{
    return unsupported(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    return unsupported(instance, "fmi3SetTime");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    return unsupported(instance, "fmi3SetContinuousStates");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
    size_t nContinuousStates)
{
    return unsupported(instance, "fmi3GetContinuousStateDerivatives");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    return unsupported(instance, "fmi3GetEventIndicators");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    return unsupported(instance, "fmi3GetContinuousStates");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
    size_t nContinuousStates)
{
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t* nEventIndicators)
{
    return unsupported(instance, "fmi3GetNumberOfEventIndicators");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t* nContinuousStates)
{
    return unsupported(instance, "fmi3GetNumberOfContinuousStates");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                    const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    return unsupported(instance, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    return unsupported(instance, "fmi3ActivateModelPartition");
}
