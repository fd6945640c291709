/*
 * FirstOrderLagC: a small FMI 2.0 co-simulation FMU written in plain C.
 *
 * The tests use it as "an FMU made by another tool": it depends on nothing of uams-cosim
 * (no Python, no pythonfmu), only on the standard FMI 2.0 headers.
 *
 * Model: first-order lag  y' = (u - y) / T,  y(start) = y0.
 * fmi2DoStep advances y with the exact zero-order-hold discretisation over the
 * communication step h (u held constant over the step):
 *
 *     y <- u + (y - u) * exp(-h / T)
 *
 * Variables (value references):
 *     0  u   Real input,           start 0,    [N.m]
 *     1  y   Real output,          y0 at fmi2ExitInitializationMode, [N.m]; no direct feedthrough
 *     2  T   Real parameter fixed, start 0.02, [s], must be finite and > 0
 *     3  y0  Real parameter fixed, start 0,    [N.m], must be finite
 *
 * Error discipline: a refused call returns fmi2Error after logging one message at fmi2Error
 * status (always, whatever fmi2SetDebugLogging said) naming the FMU, the instance, the variable
 * and the value. As the standard says of fmi2Error, the instance then stays failed:
 * fmi2ExitInitializationMode and fmi2DoStep are refused (with the first error again) until
 * fmi2Reset; getters keep working, so the last values can still be read.
 * FMU state, directional derivatives, input/output derivatives and asynchronous steps are not
 * supported: those functions return fmi2Error. A status kind that is not available is answered
 * with fmi2Discard, as the standard prescribes for fmi2Get*Status.
 *
 * Build: cc -std=c99 -Wall -Wextra -shared -fPIC -O2 -I<fmi2 headers> first_order_lag.c -lm
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MODEL_IDENTIFIER "FirstOrderLagC"
#define MODEL_GUID "{5a1d3c2e-7f40-4b8e-9c61-0e2f4a7b9d13}"

enum { VR_U = 0, VR_Y = 1, VR_T = 2, VR_Y0 = 3, N_VARIABLES = 4 };

static const char *const VARIABLE_NAMES[N_VARIABLES] = {"u", "y", "T", "y0"};
static const char *const VARIABLE_UNITS[N_VARIABLES] = {"N.m", "N.m", "s", "N.m"};

#define START_U 0.0
#define START_T 0.02
#define START_Y0 0.0

/* Life cycle of an instance (FMI 2.0 CS state machine, without the asynchronous states). */
typedef enum {
    STATE_INSTANTIATED = 1 << 0,
    STATE_INITIALIZATION_MODE = 1 << 1,
    STATE_STEP_COMPLETE = 1 << 2,
    STATE_TERMINATED = 1 << 3
} State;

#define ANY_STATE (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE | \
                   STATE_TERMINATED)

#define MESSAGE_SIZE 512

typedef struct {
    fmi2CallbackFunctions callbacks; /* copied: the importer's struct need not outlive the call */
    char *instance_name;
    State state;
    fmi2Boolean logging_on;
    int failed;                      /* an fmi2Error was returned: see the error discipline */
    char failure[MESSAGE_SIZE];      /* the first error message */
    fmi2Real time;
    fmi2Real u, y, T, y0;
} Instance;

/* ---------------------------------------------------------------------------------------- */
/* Logging                                                                                  */

/* Format a real so that it reads back to the same double, as briefly as possible. */
static void format_real(char *buffer, size_t size, double value)
{
    int precision;
    for (precision = 1; precision <= 17; precision++) {
        snprintf(buffer, size, "%.*g", precision, value);
        if (!isfinite(value) || strtod(buffer, NULL) == value) {
            return;
        }
    }
}

/* Pass a finished message to the logger. The logger treats its message as a printf format,
   so '%' is doubled. */
static void emit(const Instance *inst, fmi2Status status, const char *category, const char *text)
{
    char escaped[2 * MESSAGE_SIZE];
    size_t i, j = 0;

    if (inst->callbacks.logger == NULL) {
        return;
    }
    for (i = 0; text[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%') {
            escaped[j++] = '%';
        }
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->instance_name, status,
                           category, escaped);
}

/* Write "FirstOrderLagC '<instance>': <formatted message>" into text (truncated if long). */
static void compose(char *text, size_t size, const Instance *inst, const char *format,
                    va_list args)
{
    int n = snprintf(text, size, MODEL_IDENTIFIER " '%s': ", inst->instance_name);
    if (n >= 0 && (size_t)n < size) {
        vsnprintf(text + n, size - (size_t)n, format, args);
    }
}

/* Log at fmi2Error status, remember the first failure, and return fmi2Error. */
static fmi2Status fail(Instance *inst, const char *format, ...)
{
    char text[MESSAGE_SIZE];
    va_list args;

    va_start(args, format);
    compose(text, sizeof text, inst, format, args);
    va_end(args);
    if (!inst->failed) {
        inst->failed = 1;
        memcpy(inst->failure, text, sizeof inst->failure);
    }
    emit(inst, fmi2Error, "logStatusError", text);
    return fmi2Error;
}

/* Log a message at the given status that is not an error, when debug logging is on. */
static void note(const Instance *inst, fmi2Status status, const char *category,
                 const char *format, ...)
{
    char text[MESSAGE_SIZE];
    va_list args;

    if (!inst->logging_on) {
        return;
    }
    va_start(args, format);
    compose(text, sizeof text, inst, format, args);
    va_end(args);
    emit(inst, status, category, text);
}

#define trace(inst, ...) note((inst), fmi2OK, "logCalls", __VA_ARGS__)

static const char *state_name(State state)
{
    switch (state) {
    case STATE_INSTANTIATED: return "instantiated";
    case STATE_INITIALIZATION_MODE: return "initialization mode";
    case STATE_STEP_COMPLETE: return "step mode";
    case STATE_TERMINATED: return "terminated";
    }
    return "unknown";
}

/* Return 1 if c is an instance in one of the allowed states; otherwise log and return 0. */
static int allowed(Instance *inst, const char *function, int states)
{
    if (inst == NULL) {
        return 0; /* nobody to log to */
    }
    if (!(inst->state & states)) {
        fail(inst, "%s refused: not allowed in %s", function, state_name(inst->state));
        return 0;
    }
    return 1;
}

static void set_start_values(Instance *inst)
{
    inst->time = 0.0;
    inst->u = START_U;
    inst->T = START_T;
    inst->y0 = START_Y0;
    inst->y = START_Y0;
    inst->failed = 0;
    inst->failure[0] = '\0';
}

/* ---------------------------------------------------------------------------------------- */
/* Inquire platform and version, debug logging                                              */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!allowed(inst, "fmi2SetDebugLogging", ANY_STATE)) {
        return fmi2Error;
    }
    for (i = 0; i < nCategories; i++) {
        if (categories == NULL || categories[i] == NULL ||
            (strcmp(categories[i], "logStatusError") != 0 &&
             strcmp(categories[i], "logStatusDiscard") != 0 &&
             strcmp(categories[i], "logCalls") != 0)) {
            return fail(inst, "fmi2SetDebugLogging refused: unknown log category '%s' "
                        "(this FMU has logStatusError, logStatusDiscard and logCalls)",
                        (categories == NULL || categories[i] == NULL) ? "(null)" : categories[i]);
        }
    }
    inst->logging_on = loggingOn;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Creation and destruction                                                                 */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Instance *inst;
    Instance probe; /* lets the checks below log before an instance exists */
    size_t name_length;

    (void)fmuResourceLocation; /* no resources */
    (void)visible;             /* no user interface */

    if (functions == NULL) {
        return NULL; /* no logger to say why */
    }
    memset(&probe, 0, sizeof probe);
    probe.callbacks = *functions;
    probe.instance_name = (char *)(instanceName != NULL ? instanceName : "(null)");

    if (instanceName == NULL || instanceName[0] == '\0') {
        fail(&probe, "fmi2Instantiate refused: the instance name is empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fail(&probe, "fmi2Instantiate refused: fmuType %d requested, this FMU supports "
             "co-simulation (fmi2CoSimulation) only", (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        fail(&probe, "fmi2Instantiate refused: GUID '%s' does not match this FMU's " MODEL_GUID,
             fmuGUID != NULL ? fmuGUID : "(null)");
        return NULL;
    }
    if (functions->allocateMemory == NULL || functions->freeMemory == NULL) {
        fail(&probe, "fmi2Instantiate refused: allocateMemory and freeMemory must be given");
        return NULL;
    }

    inst = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (inst == NULL) {
        fail(&probe, "fmi2Instantiate failed: out of memory");
        return NULL;
    }
    memset(inst, 0, sizeof *inst);
    name_length = strlen(instanceName);
    inst->instance_name = (char *)functions->allocateMemory(name_length + 1, 1);
    if (inst->instance_name == NULL) {
        functions->freeMemory(inst);
        fail(&probe, "fmi2Instantiate failed: out of memory");
        return NULL;
    }
    memcpy(inst->instance_name, instanceName, name_length + 1);
    inst->callbacks = *functions;
    inst->logging_on = loggingOn;
    inst->state = STATE_INSTANTIATED;
    set_start_values(inst);
    trace(inst, "fmi2Instantiate");
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;
    fmi2CallbackFreeMemory free_memory;

    if (inst == NULL) {
        return;
    }
    trace(inst, "fmi2FreeInstance");
    free_memory = inst->callbacks.freeMemory;
    free_memory(inst->instance_name);
    free_memory(inst);
}

/* ---------------------------------------------------------------------------------------- */
/* Initialisation, termination, reset                                                       */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;

    (void)toleranceDefined; /* the discretisation is exact: no tolerance to honour */
    (void)tolerance;
    if (!allowed(inst, "fmi2SetupExperiment", STATE_INSTANTIATED)) {
        return fmi2Error;
    }
    if (!isfinite(startTime)) {
        char text[32];
        format_real(text, sizeof text, startTime);
        return fail(inst, "fmi2SetupExperiment refused: startTime = %s, expected a finite time "
                    "[s]", text);
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        char start_text[32], stop_text[32];
        format_real(start_text, sizeof start_text, startTime);
        format_real(stop_text, sizeof stop_text, stopTime);
        return fail(inst, "fmi2SetupExperiment refused: stopTime = %s is before startTime = %s "
                    "[s]", stop_text, start_text);
    }
    inst->time = startTime;
    trace(inst, "fmi2SetupExperiment(startTime = %.17g)", startTime);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, "fmi2EnterInitializationMode", STATE_INSTANTIATED)) {
        return fmi2Error;
    }
    inst->state = STATE_INITIALIZATION_MODE;
    trace(inst, "fmi2EnterInitializationMode");
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, "fmi2ExitInitializationMode", STATE_INITIALIZATION_MODE)) {
        return fmi2Error;
    }
    if (inst->failed) {
        return fail(inst, "fmi2ExitInitializationMode refused: the instance failed earlier: %s",
                    inst->failure);
    }
    inst->y = inst->y0;
    inst->state = STATE_STEP_COMPLETE;
    trace(inst, "fmi2ExitInitializationMode: y = y0 = %.17g", inst->y);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, "fmi2Terminate", STATE_STEP_COMPLETE)) {
        return fmi2Error;
    }
    inst->state = STATE_TERMINATED;
    trace(inst, "fmi2Terminate");
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, "fmi2Reset", ANY_STATE)) {
        return fmi2Error;
    }
    set_start_values(inst);
    inst->state = STATE_INSTANTIATED;
    trace(inst, "fmi2Reset");
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Getting and setting variable values                                                      */

static fmi2Status unknown_reference(Instance *inst, const char *function, fmi2ValueReference vr,
                                    const char *type)
{
    if (vr < N_VARIABLES) {
        return fail(inst, "%s refused: value reference %u (%s) is a Real, not a%s %s", function,
                    vr, VARIABLE_NAMES[vr], type[0] == 'I' ? "n" : "", type);
    }
    return fail(inst, "%s refused: unknown value reference %u (this FMU has %s variables "
                "0..%d: u, y, T, y0)", function, vr, type[0] == 'R' ? "Real" : "only Real",
                N_VARIABLES - 1);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    size_t i;

    if (!allowed(inst, "fmi2GetReal", ANY_STATE)) {
        return fmi2Error;
    }
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        return fail(inst, "fmi2GetReal refused: null vr or value array for %zu values", nvr);
    }
    for (i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case VR_U: value[i] = inst->u; break;
        case VR_Y:
            /* before fmi2ExitInitializationMode, y is what it will start from */
            value[i] = (inst->state & (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE))
                       ? inst->y0 : inst->y;
            break;
        case VR_T: value[i] = inst->T; break;
        case VR_Y0: value[i] = inst->y0; break;
        default: return unknown_reference(inst, "fmi2GetReal", vr[i], "Real");
        }
    }
    return fmi2OK;
}

/* Check and store one Real value; return fmi2Error with a message if it is refused. */
static fmi2Status set_one_real(Instance *inst, fmi2ValueReference vr, fmi2Real value)
{
    char text[32];
    const int before_init = (inst->state & (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE)) != 0;

    if (vr >= N_VARIABLES) {
        return unknown_reference(inst, "fmi2SetReal", vr, "Real");
    }
    format_real(text, sizeof text, value);
    if (vr == VR_Y) {
        return fail(inst, "fmi2SetReal refused: output y = %s cannot be set (it is calculated "
                    "from y0 and u)", text);
    }
    if (vr == VR_U) {
        if (!(inst->state & (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE |
                             STATE_STEP_COMPLETE))) {
            return fail(inst, "fmi2SetReal refused: input u = %s cannot be set in %s", text,
                        state_name(inst->state));
        }
        if (!isfinite(value)) {
            return fail(inst, "fmi2SetReal refused: input u = %s, expected a finite value [N.m]",
                        text);
        }
        inst->u = value;
        return fmi2OK;
    }
    /* a fixed parameter: T or y0 */
    if (!before_init) {
        return fail(inst, "fmi2SetReal refused: parameter %s = %s is fixed and can only be set "
                    "before fmi2ExitInitializationMode", VARIABLE_NAMES[vr], text);
    }
    if (!isfinite(value)) {
        return fail(inst, "fmi2SetReal refused: parameter %s = %s, expected a finite value [%s]",
                    VARIABLE_NAMES[vr], text, VARIABLE_UNITS[vr]);
    }
    if (vr == VR_T) {
        if (!(value > 0.0)) {
            return fail(inst, "fmi2SetReal refused: parameter T = %s, expected a time constant "
                        "> 0 [s]", text);
        }
        inst->T = value;
    } else {
        inst->y0 = value;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    Instance *inst = (Instance *)c;
    fmi2Status status = fmi2OK;
    size_t i;

    if (!allowed(inst, "fmi2SetReal", ANY_STATE)) {
        return fmi2Error;
    }
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        return fail(inst, "fmi2SetReal refused: null vr or value array for %zu values", nvr);
    }
    for (i = 0; i < nvr; i++) {
        /* every value is checked (and every refusal logged); refused values are not stored */
        if (set_one_real(inst, vr[i], value[i]) != fmi2OK) {
            status = fmi2Error;
        }
    }
    return status;
}

/* This FMU has no Integer, Boolean or String variables: any value reference is refused. */
#define NO_VARIABLES_OF_TYPE(function, type)                                                 \
    Instance *inst = (Instance *)c;                                                          \
    (void)value;                                                                             \
    if (!allowed(inst, function, ANY_STATE)) {                                               \
        return fmi2Error;                                                                    \
    }                                                                                        \
    if (nvr == 0) {                                                                          \
        return fmi2OK;                                                                       \
    }                                                                                        \
    if (vr == NULL) {                                                                        \
        return fail(inst, function " refused: null vr array for %zu values", nvr);           \
    }                                                                                        \
    return unknown_reference(inst, function, vr[0], type)

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    NO_VARIABLES_OF_TYPE("fmi2GetInteger", "Integer");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    NO_VARIABLES_OF_TYPE("fmi2GetBoolean", "Boolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    NO_VARIABLES_OF_TYPE("fmi2GetString", "String");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    NO_VARIABLES_OF_TYPE("fmi2SetInteger", "Integer");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    NO_VARIABLES_OF_TYPE("fmi2SetBoolean", "Boolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    NO_VARIABLES_OF_TYPE("fmi2SetString", "String");
}

/* ---------------------------------------------------------------------------------------- */
/* Not supported (capability flags false in modelDescription.xml): fmi2Error                */

static fmi2Status unsupported(fmi2Component c, const char *function, const char *capability)
{
    Instance *inst = (Instance *)c;

    if (inst == NULL) {
        return fmi2Error;
    }
    return fail(inst, "%s is not supported (%s=\"false\")", function, capability);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2GetFMUstate", "canGetAndSetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2SetFMUstate", "canGetAndSetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2FreeFMUstate", "canGetAndSetFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize", "canSerializeFMUstate");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder=\"0\", "
                       "i.e. canProvideOutputDerivatives");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep", "canRunAsynchronuously");
}

/* ---------------------------------------------------------------------------------------- */
/* Stepping                                                                                 */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = (Instance *)c;
    const fmi2Real h = communicationStepSize;

    (void)noSetFMUStatePriorToCurrentPoint; /* no FMU state to keep */
    if (!allowed(inst, "fmi2DoStep", STATE_STEP_COMPLETE)) {
        return fmi2Error;
    }
    if (inst->failed) {
        return fail(inst, "fmi2DoStep refused: the instance failed earlier: %s", inst->failure);
    }
    if (!isfinite(currentCommunicationPoint) || !isfinite(h) || h < 0.0) {
        char t_text[32], h_text[32];
        format_real(t_text, sizeof t_text, currentCommunicationPoint);
        format_real(h_text, sizeof h_text, h);
        return fail(inst, "fmi2DoStep refused: communication step %s at t = %s, expected a "
                    "finite step >= 0 [s] at a finite time", h_text, t_text);
    }
    /* exact for u held constant over [t, t + h] */
    inst->y = inst->u + (inst->y - inst->u) * exp(-h / inst->T);
    inst->time = currentCommunicationPoint + h;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Status inquiry: steps are never asynchronous and never discarded                         */

static fmi2Status status_not_available(fmi2Component c, const char *function, fmi2StatusKind s)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, function, ANY_STATE)) {
        return fmi2Error;
    }
    /* fmi2Discard, not fmi2Error: the instance is fine, only this status is not available */
    note(inst, fmi2Discard, "logStatusDiscard", "%s: status kind %d is not available "
         "(fmi2DoStep never returns fmi2Pending or fmi2Discard)", function, (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)value;
    return status_not_available(c, "fmi2GetStatus", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, "fmi2GetRealStatus", ANY_STATE)) {
        return fmi2Error;
    }
    if (s == fmi2LastSuccessfulTime && value != NULL) {
        *value = inst->time;
        return fmi2OK;
    }
    return status_not_available(c, "fmi2GetRealStatus", s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)value;
    return status_not_available(c, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, "fmi2GetBooleanStatus", ANY_STATE)) {
        return fmi2Error;
    }
    if (s == fmi2Terminated && value != NULL) {
        *value = fmi2False; /* the slave never asks to end the simulation */
        return fmi2OK;
    }
    return status_not_available(c, "fmi2GetBooleanStatus", s);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)value;
    return status_not_available(c, "fmi2GetStringStatus", s);
}
