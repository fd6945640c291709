/*
 * The FMI 2.0 co-simulation functions of the tests' plain C FMUs (see frame.h).
 *
 * Error discipline: a refused call returns fmi2Error after logging one message at fmi2Error
 * status (always, whatever fmi2SetDebugLogging said) naming the FMU, the instance, the
 * variable and the value. The instance then stays failed: fmi2ExitInitializationMode and
 * fmi2DoStep are refused (with the first error again) until fmi2Reset; getters keep working.
 * A step that ends the simulation returns fmi2Discard (logged at fmi2Discard status); the
 * instance is then in the "step failed" state, where values and statuses can be read and
 * fmi2Terminate, fmi2Reset or fmi2FreeInstance called, but not fmi2DoStep.
 * FMU state, directional derivatives, input/output derivatives and asynchronous steps are not
 * supported: those functions return fmi2Error. A status kind that is not available is answered
 * with fmi2Discard, as the standard prescribes for fmi2Get*Status.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"

#define ANY_STATE (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE | \
                   STATE_STEP_FAILED | STATE_TERMINATED)
#define BEFORE_INIT_END (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE)
#define INPUTS_SETTABLE (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE | STATE_STEP_COMPLETE)

/* relative mismatch allowed between fmi2DoStep's communication point and the time reached,
   for rounding in the importer's sums of steps */
#define TIME_MATCH 1e-9

static const char *const TYPE_NAMES[] = {"Real", "Integer", "Boolean", "String"};
static const char *const CAUSALITY_NAMES[] = {"parameter", "input", "output"};

/* ---------------------------------------------------------------------------------------- */
/* Logging                                                                                  */

void format_real(char *buffer, size_t size, double value)
{
    int precision;
    for (precision = 1; precision <= 17; precision++) {
        snprintf(buffer, size, "%.*g", precision, value);
        if (!isfinite(value) || strtod(buffer, NULL) == value) {
            return;
        }
    }
}

/* Pass a finished message to the logger, which treats it as a printf format: '%' doubled. */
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
    inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, status, category,
                           escaped);
}

/* "<identifier> '<instance>': <formatted message>" into text (truncated if long). */
static void compose(char *text, size_t size, const Instance *inst, const char *format,
                    va_list args)
{
    int n = snprintf(text, size, "%s '%s': ", MODEL.identifier, inst->name);
    if (n >= 0 && (size_t)n < size) {
        vsnprintf(text + n, size - (size_t)n, format, args);
    }
}

fmi2Status fail(Instance *inst, const char *format, ...)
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

void report(const Instance *inst, fmi2Status status, const char *category,
            const char *format, ...)
{
    char text[MESSAGE_SIZE];
    va_list args;

    va_start(args, format);
    compose(text, sizeof text, inst, format, args);
    va_end(args);
    emit(inst, status, category, text);
}

/* A trace of the life-cycle calls, when debug logging is on. */
static void trace(const Instance *inst, const char *function)
{
    if (inst->logging_on) {
        report(inst, fmi2OK, "logCalls", "%s", function);
    }
}

static const char *state_name(State state)
{
    switch (state) {
    case STATE_INSTANTIATED: return "instantiated";
    case STATE_INITIALIZATION_MODE: return "initialization mode";
    case STATE_STEP_COMPLETE: return "step mode";
    case STATE_STEP_FAILED: return "step failed (fmi2DoStep returned fmi2Discard)";
    case STATE_TERMINATED: return "terminated";
    }
    return "unknown";
}

/* 1 if inst is an instance in one of the allowed states; otherwise log and return 0. */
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

/* ---------------------------------------------------------------------------------------- */
/* Strings owned by an instance                                                             */

fmi2Status copy_string(Instance *inst, char **slot, const char *text)
{
    size_t length = strlen(text);
    char *copy = (char *)inst->callbacks.allocateMemory(length + 1, 1);

    if (copy == NULL) {
        return fail(inst, "out of memory for a string of %zu characters", length);
    }
    memcpy(copy, text, length + 1);
    free_string(inst, slot);
    *slot = copy;
    return fmi2OK;
}

void free_string(Instance *inst, char **slot)
{
    if (*slot != NULL) {
        inst->callbacks.freeMemory(*slot);
        *slot = NULL;
    }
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
    static const char *const KNOWN[] = {"logStatusError", "logStatusDiscard", "logCalls"};
    Instance *inst = (Instance *)c;
    size_t i, k;

    if (!allowed(inst, "fmi2SetDebugLogging", ANY_STATE)) {
        return fmi2Error;
    }
    if (nCategories > 0 && categories == NULL) {
        return fail(inst, "fmi2SetDebugLogging refused: null categories array for %zu "
                    "categories", nCategories);
    }
    for (i = 0; i < nCategories; i++) {
        for (k = 0; k < sizeof KNOWN / sizeof KNOWN[0]; k++) {
            if (categories[i] != NULL && strcmp(categories[i], KNOWN[k]) == 0) {
                break;
            }
        }
        if (k == sizeof KNOWN / sizeof KNOWN[0]) {
            return fail(inst, "fmi2SetDebugLogging refused: unknown log category '%s' "
                        "(this FMU has logStatusError, logStatusDiscard and logCalls)",
                        categories[i] != NULL ? categories[i] : "(null)");
        }
    }
    inst->logging_on = loggingOn;
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Creation and destruction                                                                 */

/* Start values, time and failure cleared: the state after fmi2Instantiate or fmi2Reset. */
static fmi2Status restart(Instance *inst)
{
    inst->failed = 0;
    inst->failure[0] = '\0';
    inst->start_time = 0.0;
    inst->time = 0.0;
    inst->terminated = fmi2False;
    inst->state = STATE_INSTANTIATED;
    return MODEL.set_start_values(inst);
}

static void release(Instance *inst)
{
    fmi2CallbackFreeMemory free_memory = inst->callbacks.freeMemory;

    if (inst->data != NULL && MODEL.release != NULL) {
        MODEL.release(inst);
    }
    free_memory(inst->data);
    free_memory(inst->name);
    free_memory(inst);
}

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
    probe.name = (char *)(instanceName != NULL ? instanceName : "(null)");

    if (instanceName == NULL || instanceName[0] == '\0') {
        fail(&probe, "fmi2Instantiate refused: the instance name is empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fail(&probe, "fmi2Instantiate refused: fmuType %d requested, this FMU supports "
             "co-simulation (fmi2CoSimulation) only", (int)fmuType);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, MODEL.guid) != 0) {
        fail(&probe, "fmi2Instantiate refused: GUID '%s' does not match this FMU's %s",
             fmuGUID != NULL ? fmuGUID : "(null)", MODEL.guid);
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
    inst->callbacks = *functions;
    name_length = strlen(instanceName);
    inst->name = (char *)functions->allocateMemory(name_length + 1, 1);
    inst->data = functions->allocateMemory(1, MODEL.data_size);
    if (inst->data != NULL) {
        memset(inst->data, 0, MODEL.data_size); /* the model's strings start as NULL */
    }
    if (inst->name == NULL || inst->data == NULL) {
        fail(&probe, "fmi2Instantiate failed: out of memory");
        release(inst);
        return NULL;
    }
    memcpy(inst->name, instanceName, name_length + 1);
    inst->logging_on = loggingOn;
    if (restart(inst) != fmi2OK) {
        release(inst);
        return NULL;
    }
    trace(inst, "fmi2Instantiate");
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (inst == NULL) {
        return;
    }
    trace(inst, "fmi2FreeInstance");
    release(inst);
}

/* ---------------------------------------------------------------------------------------- */
/* Initialisation, termination, reset                                                       */

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *inst = (Instance *)c;

    (void)toleranceDefined; /* the models are exact: no tolerance to honour */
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
    inst->start_time = startTime;
    inst->time = startTime;
    trace(inst, "fmi2SetupExperiment");
    return fmi2OK;
}

/* A life-cycle call that only moves an instance from one of the states in from to state to. */
static fmi2Status move(fmi2Component c, const char *function, int from, State to)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, function, from)) {
        return fmi2Error;
    }
    inst->state = to;
    trace(inst, function);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return move(c, "fmi2EnterInitializationMode", STATE_INSTANTIATED, STATE_INITIALIZATION_MODE);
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
    if (MODEL.exit_initialization != NULL) {
        MODEL.exit_initialization(inst);
    }
    inst->state = STATE_STEP_COMPLETE;
    trace(inst, "fmi2ExitInitializationMode");
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    return move(c, "fmi2Terminate", STATE_STEP_COMPLETE | STATE_STEP_FAILED, STATE_TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, "fmi2Reset", ANY_STATE)) {
        return fmi2Error;
    }
    trace(inst, "fmi2Reset");
    return restart(inst);
}

/* ---------------------------------------------------------------------------------------- */
/* Getting and setting variable values                                                      */

/* Append ", <vr> <name>" for every variable of the type to list (truncated if long). */
static void list_variables(char *list, size_t size, VariableType type)
{
    size_t vr, used = 0;
    int n;

    list[0] = '\0';
    for (vr = 0; vr < MODEL.n_variables && used < size; vr++) {
        if (MODEL.variables[vr].type != type) {
            continue;
        }
        n = snprintf(list + used, size - used, "%s%zu %s", used > 0 ? ", " : "", vr,
                     MODEL.variables[vr].name);
        if (n < 0) {
            return;
        }
        used += (size_t)n;
    }
    if (list[0] == '\0') {
        snprintf(list, size, "none");
    }
}

/* The variable behind vr if it has the type of the call; otherwise log and return NULL. */
static const Variable *lookup(Instance *inst, const char *function, fmi2ValueReference vr,
                              VariableType type)
{
    const Variable *var;
    char list[256];

    if (vr >= MODEL.n_variables) {
        list_variables(list, sizeof list, type);
        fail(inst, "%s refused: unknown value reference %u (this FMU's %s variables: %s)",
             function, vr, TYPE_NAMES[type], list);
        return NULL;
    }
    var = &MODEL.variables[vr];
    if (var->type != type) {
        fail(inst, "%s refused: value reference %u (%s) is %s %s, not %s %s", function, vr,
             var->name, var->type == TYPE_INTEGER ? "an" : "a", TYPE_NAMES[var->type],
             type == TYPE_INTEGER ? "an" : "a", TYPE_NAMES[type]);
        return NULL;
    }
    return var;
}

/* value as text, for messages */
static void format_value(char *text, size_t size, VariableType type, Value value)
{
    switch (type) {
    case TYPE_REAL: format_real(text, size, value.real); break;
    case TYPE_INTEGER: snprintf(text, size, "%d", (int)value.integer); break;
    case TYPE_BOOLEAN: snprintf(text, size, "%d", (int)value.boolean); break;
    case TYPE_STRING:
        if (value.string == NULL) {
            snprintf(text, size, "(null)");
        } else {
            snprintf(text, size, "'%s'", value.string);
        }
        break;
    }
}

/* Check and store one value; fmi2Error (after one message) if it is refused. */
static fmi2Status set_one(Instance *inst, const char *function, fmi2ValueReference vr,
                          VariableType type, Value value)
{
    const Variable *var = lookup(inst, function, vr, type);
    char text[64];

    if (var == NULL) {
        return fmi2Error;
    }
    if (var->causality == CAUSALITY_OUTPUT) {
        format_value(text, sizeof text, type, value); /* only to refuse: hot path */
        return fail(inst, "%s refused: output %s = %s cannot be set (it is calculated by the "
                    "FMU)", function, var->name, text);
    }
    if (var->causality == CAUSALITY_PARAMETER && !(inst->state & BEFORE_INIT_END)) {
        format_value(text, sizeof text, type, value);
        return fail(inst, "%s refused: parameter %s = %s is fixed and can only be set before "
                    "fmi2ExitInitializationMode (now in %s)", function, var->name, text,
                    state_name(inst->state));
    }
    if (var->causality == CAUSALITY_INPUT && !(inst->state & INPUTS_SETTABLE)) {
        format_value(text, sizeof text, type, value);
        return fail(inst, "%s refused: input %s = %s cannot be set in %s", function,
                    var->name, text, state_name(inst->state));
    }
    if (type == TYPE_REAL && !isfinite(value.real)) {
        char unit[48] = "";
        if (var->unit != NULL) {
            snprintf(unit, sizeof unit, " [%s]", var->unit);
        }
        format_value(text, sizeof text, type, value);
        return fail(inst, "%s refused: %s %s = %s, expected a finite value%s", function,
                    CAUSALITY_NAMES[var->causality], var->name, text, unit);
    }
    if (type == TYPE_BOOLEAN && value.boolean != fmi2True && value.boolean != fmi2False) {
        format_value(text, sizeof text, type, value);
        return fail(inst, "%s refused: %s %s = %s, expected fmi2True (1) or fmi2False (0)",
                    function, CAUSALITY_NAMES[var->causality], var->name, text);
    }
    if (type == TYPE_STRING && value.string == NULL) {
        return fail(inst, "%s refused: %s %s = (null), expected a string", function,
                    CAUSALITY_NAMES[var->causality], var->name);
    }
    return MODEL.set(inst, vr, value);
}

/* 1 if an fmi2Get<Type> or fmi2Set<Type> call of nvr values may go on (an instance, and
   both arrays unless nvr is 0); otherwise log and return 0. */
static int array_call_allowed(Instance *inst, const char *function, size_t nvr, const void *vr,
                              const void *value)
{
    if (!allowed(inst, function, ANY_STATE)) {
        return 0;
    }
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        fail(inst, "%s refused: null vr or value array for %zu values", function, nvr);
        return 0;
    }
    return 1;
}

/* Define fmi2Get<Type>: check, then read each value through the model. */
#define DEFINE_GET(function, type, c_type, member)                                           \
fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,              \
                    c_type value[])                                                          \
{                                                                                            \
    Instance *inst = (Instance *)c;                                                          \
    Value v;                                                                                 \
    size_t i;                                                                                \
    if (!array_call_allowed(inst, #function, nvr, vr, value)) {                              \
        return fmi2Error;                                                                    \
    }                                                                                        \
    for (i = 0; i < nvr; i++) {                                                              \
        if (lookup(inst, #function, vr[i], type) == NULL ||                                  \
            MODEL.get(inst, vr[i], &v) != fmi2OK) {                                          \
            return fmi2Error;                                                                \
        }                                                                                    \
        value[i] = v.member;                                                                 \
    }                                                                                        \
    return fmi2OK;                                                                           \
}

/* Define fmi2Set<Type>: every value is checked (and every refusal logged); refused values are
   not stored. */
#define DEFINE_SET(function, type, c_type, member)                                           \
fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,              \
                    const c_type value[])                                                    \
{                                                                                            \
    Instance *inst = (Instance *)c;                                                          \
    fmi2Status status = fmi2OK;                                                              \
    Value v;                                                                                 \
    size_t i;                                                                                \
    if (!array_call_allowed(inst, #function, nvr, vr, value)) {                              \
        return fmi2Error;                                                                    \
    }                                                                                        \
    for (i = 0; i < nvr; i++) {                                                              \
        v.member = value[i];                                                                 \
        if (set_one(inst, #function, vr[i], type, v) != fmi2OK) {                            \
            status = fmi2Error;                                                              \
        }                                                                                    \
    }                                                                                        \
    return status;                                                                           \
}

DEFINE_GET(fmi2GetReal, TYPE_REAL, fmi2Real, real)
DEFINE_GET(fmi2GetInteger, TYPE_INTEGER, fmi2Integer, integer)
DEFINE_GET(fmi2GetBoolean, TYPE_BOOLEAN, fmi2Boolean, boolean)
DEFINE_GET(fmi2GetString, TYPE_STRING, fmi2String, string)
DEFINE_SET(fmi2SetReal, TYPE_REAL, fmi2Real, real)
DEFINE_SET(fmi2SetInteger, TYPE_INTEGER, fmi2Integer, integer)
DEFINE_SET(fmi2SetBoolean, TYPE_BOOLEAN, fmi2Boolean, boolean)
DEFINE_SET(fmi2SetString, TYPE_STRING, fmi2String, string)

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
    const fmi2Real t = currentCommunicationPoint, h = communicationStepSize;
    fmi2Status status;

    (void)noSetFMUStatePriorToCurrentPoint; /* no FMU state to keep */
    if (!allowed(inst, "fmi2DoStep", STATE_STEP_COMPLETE)) {
        return fmi2Error;
    }
    if (inst->failed) {
        return fail(inst, "fmi2DoStep refused: the instance failed earlier: %s", inst->failure);
    }
    if (!isfinite(t) || !isfinite(h) || h < 0.0) {
        char t_text[32], h_text[32];
        format_real(t_text, sizeof t_text, t);
        format_real(h_text, sizeof h_text, h);
        return fail(inst, "fmi2DoStep refused: communication step %s at t = %s, expected a "
                    "finite step >= 0 [s] at a finite time", h_text, t_text);
    }
    if (fabs(t - inst->time) > TIME_MATCH * (1.0 + fabs(t))) {
        char t_text[32], time_text[32];
        format_real(t_text, sizeof t_text, t);
        format_real(time_text, sizeof time_text, inst->time);
        return fail(inst, "fmi2DoStep refused: currentCommunicationPoint = %s, expected the "
                    "time reached by the previous step (or the start time), %s [s]", t_text,
                    time_text);
    }
    status = MODEL.do_step(inst, t, h);
    if (status == fmi2Discard) {
        inst->state = STATE_STEP_FAILED;
    }
    return status;
}

/* ---------------------------------------------------------------------------------------- */
/* Status inquiry: steps are never asynchronous                                             */

/* The answer for a status kind that is not available: fmi2Discard, not fmi2Error (the
   instance is fine, only this status is not available). */
static fmi2Status status_not_available(fmi2Component c, const char *function, fmi2StatusKind s)
{
    Instance *inst = (Instance *)c;

    if (!allowed(inst, function, ANY_STATE)) {
        return fmi2Error;
    }
    if (inst->logging_on) {
        report(inst, fmi2Discard, "logStatusDiscard", "%s: status kind %d is not available "
               "(fmi2DoStep never returns fmi2Pending)", function, (int)s);
    }
    return fmi2Discard;
}

/* The body of an fmi2Get<Type>Status that answers one status kind with the value of what. */
#define ONE_STATUS(function, kind, what)                                                     \
    Instance *inst = (Instance *)c;                                                          \
    if (allowed(inst, function, ANY_STATE) && s == kind && value != NULL) {                  \
        *value = what;                                                                       \
        return fmi2OK;                                                                       \
    }                                                                                        \
    return status_not_available(c, function, s)

/* An fmi2Get<Type>Status that answers no status kind. */
#define NO_STATUS(function, type)                                                            \
    fmi2Status function(fmi2Component c, const fmi2StatusKind s, type *value)                \
    {                                                                                        \
        (void)value;                                                                         \
        return status_not_available(c, #function, s);                                        \
    }

NO_STATUS(fmi2GetStatus, fmi2Status)
NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS(fmi2GetStringStatus, fmi2String)

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    ONE_STATUS("fmi2GetRealStatus", fmi2LastSuccessfulTime, inst->time);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    ONE_STATUS("fmi2GetBooleanStatus", fmi2Terminated, inst->terminated);
}
