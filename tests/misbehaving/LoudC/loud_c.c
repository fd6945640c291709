/*
 * LoudC: an FMU that logs errors and still returns fmi2OK, or logs at every step (a test FMU
 * on tests/c_frame/frame.h; messages are logged whether or not debug logging is on).
 *
 *     y = u                 (direct feedthrough)
 *
 * error_in (Integer parameter) chooses the call that logs one message at fmi2Error status and
 * returns fmi2OK all the same, once the time reached is at least switch_at [s]:
 * 1 fmi2ExitInitializationMode, 2 fmi2DoStep, 3 fmi2GetReal of y, 4 fmi2SetReal of u
 * (0: none). chatter > 0 logs a warning of that many characters (at most MAX_CHATTER) at
 * every fmi2DoStep.
 */
#include <string.h>

#include "frame.h"

#define MAX_CHATTER 400

enum { VR_U, VR_Y, VR_ERROR_IN, VR_SWITCH_AT, VR_CHATTER, N_VARIABLES };
enum { IN_EXIT_INITIALIZATION = 1, IN_DO_STEP = 2, IN_GET_REAL = 3, IN_SET_REAL = 4 };

static const Variable VARIABLES[N_VARIABLES] = {
    {"u", TYPE_REAL, CAUSALITY_INPUT, NULL},
    {"y", TYPE_REAL, CAUSALITY_OUTPUT, NULL},
    {"error_in", TYPE_INTEGER, CAUSALITY_PARAMETER, NULL},
    {"switch_at", TYPE_REAL, CAUSALITY_PARAMETER, "s"},
    {"chatter", TYPE_INTEGER, CAUSALITY_PARAMETER, NULL},
};

typedef struct {
    fmi2Real u, switch_at;
    fmi2Integer error_in, chatter, steps;
} Data;

static fmi2Status set_start_values(Instance *inst)
{
    Data *d = (Data *)inst->data;

    memset(d, 0, sizeof *d);
    return fmi2OK;
}

/* The error message of call `where`, logged with fmi2OK returned, if it is the chosen one. */
static void error_in(Instance *inst, int where, const char *call)
{
    const Data *d = (const Data *)inst->data;
    char t_text[32];

    if (d->error_in == where && inst->time >= d->switch_at) {
        format_real(t_text, sizeof t_text, inst->time);
        report(inst, fmi2Error, "logStatusError", "%s went wrong at t = %s s (returning fmi2OK "
               "all the same)", call, t_text);
    }
}

static fmi2Status get(Instance *inst, fmi2ValueReference vr, Value *value)
{
    const Data *d = (const Data *)inst->data;

    switch (vr) {
    case VR_U: value->real = d->u; break;
    case VR_Y:
        error_in(inst, IN_GET_REAL, "fmi2GetReal");
        value->real = d->u;
        break;
    case VR_ERROR_IN: value->integer = d->error_in; break;
    case VR_SWITCH_AT: value->real = d->switch_at; break;
    case VR_CHATTER: value->integer = d->chatter; break;
    }
    return fmi2OK;
}

static fmi2Status set(Instance *inst, fmi2ValueReference vr, Value value)
{
    Data *d = (Data *)inst->data;

    switch (vr) {
    case VR_U:
        error_in(inst, IN_SET_REAL, "fmi2SetReal");
        d->u = value.real;
        break;
    case VR_ERROR_IN: d->error_in = value.integer; break;
    case VR_SWITCH_AT: d->switch_at = value.real; break;
    case VR_CHATTER: d->chatter = value.integer; break;
    }
    return fmi2OK;
}

static void exit_initialization(Instance *inst)
{
    error_in(inst, IN_EXIT_INITIALIZATION, "fmi2ExitInitializationMode");
}

static fmi2Status do_step(Instance *inst, fmi2Real t, fmi2Real h)
{
    Data *d = (Data *)inst->data;
    char padding[MAX_CHATTER + 1];
    int n = d->chatter < MAX_CHATTER ? (int)d->chatter : MAX_CHATTER;

    inst->time = t + h;
    d->steps++;
    error_in(inst, IN_DO_STEP, "fmi2DoStep");
    if (n > 0) {
        memset(padding, 'x', (size_t)n);
        padding[n] = '\0';
        report(inst, fmi2Warning, "logStatusWarning", "step %d: %s", (int)d->steps, padding);
    }
    return fmi2OK;
}

const Model MODEL = {
    .identifier = "LoudC", .guid = "{6a1f4e2c-8b3d-4c7e-9f05-2d8e1b7a3c64}",
    .variables = VARIABLES, .n_variables = N_VARIABLES, .data_size = sizeof(Data),
    .set_start_values = set_start_values, .get = get, .set = set,
    .exit_initialization = exit_initialization, .do_step = do_step,
};
