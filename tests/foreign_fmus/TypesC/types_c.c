/*
 * TypesC: one variable of every FMI 2.0 type, with direct feedthrough (see tests/c_frame/frame.h).
 *
 *     y_real   = gain * u_real + u_int
 *     y_int    = u_int + offset_int        (fmi2Error if it leaves the fmi2Integer range)
 *     y_bool   = invert ? !u_bool : u_bool
 *     positive = y_real > 0
 *     count    = number of fmi2DoStep calls since fmi2Instantiate or fmi2Reset
 *     label    = a String parameter, readable with fmi2GetString
 *
 * The outputs other than count are computed from the current inputs whenever they are read,
 * so a new input shows in the outputs at once (direct feedthrough, as ModelStructure says).
 */
#include <limits.h>

#include "frame.h"

enum {
    VR_U_REAL, VR_U_INT, VR_U_BOOL, VR_Y_REAL, VR_Y_INT, VR_Y_BOOL, VR_COUNT, VR_POSITIVE,
    VR_GAIN, VR_OFFSET_INT, VR_INVERT, VR_LABEL, N_VARIABLES
};

static const Variable VARIABLES[N_VARIABLES] = {
    {"u_real", TYPE_REAL, CAUSALITY_INPUT, NULL},
    {"u_int", TYPE_INTEGER, CAUSALITY_INPUT, NULL},
    {"u_bool", TYPE_BOOLEAN, CAUSALITY_INPUT, NULL},
    {"y_real", TYPE_REAL, CAUSALITY_OUTPUT, NULL},
    {"y_int", TYPE_INTEGER, CAUSALITY_OUTPUT, NULL},
    {"y_bool", TYPE_BOOLEAN, CAUSALITY_OUTPUT, NULL},
    {"count", TYPE_INTEGER, CAUSALITY_OUTPUT, NULL},
    {"positive", TYPE_BOOLEAN, CAUSALITY_OUTPUT, NULL},
    {"gain", TYPE_REAL, CAUSALITY_PARAMETER, NULL},
    {"offset_int", TYPE_INTEGER, CAUSALITY_PARAMETER, NULL},
    {"invert", TYPE_BOOLEAN, CAUSALITY_PARAMETER, NULL},
    {"label", TYPE_STRING, CAUSALITY_PARAMETER, NULL},
};

typedef struct {
    fmi2Real u_real, gain;
    fmi2Integer u_int, offset_int, count;
    fmi2Boolean u_bool, invert;
    char *label;
} Data;

static fmi2Status set_start_values(Instance *inst)
{
    Data *d = (Data *)inst->data;

    d->u_real = 0.0;
    d->u_int = 0;
    d->u_bool = fmi2False;
    d->count = 0;
    d->gain = 1.0;
    d->offset_int = 0;
    d->invert = fmi2True;
    return copy_string(inst, &d->label, "none");
}

static fmi2Real y_real(const Data *d)
{
    return d->gain * d->u_real + (fmi2Real)d->u_int;
}

static fmi2Status get(Instance *inst, fmi2ValueReference vr, Value *value)
{
    const Data *d = (const Data *)inst->data;
    long long sum;

    switch (vr) {
    case VR_U_REAL: value->real = d->u_real; break;
    case VR_U_INT: value->integer = d->u_int; break;
    case VR_U_BOOL: value->boolean = d->u_bool; break;
    case VR_Y_REAL: value->real = y_real(d); break;
    case VR_Y_INT:
        sum = (long long)d->u_int + (long long)d->offset_int;
        if (sum < INT_MIN || sum > INT_MAX) {
            return fail(inst, "output y_int = u_int + offset_int = %d + %d = %lld is outside "
                        "the fmi2Integer range [%d, %d]", (int)d->u_int, (int)d->offset_int,
                        sum, INT_MIN, INT_MAX);
        }
        value->integer = (fmi2Integer)sum;
        break;
    case VR_Y_BOOL: value->boolean = (d->invert ? !d->u_bool : d->u_bool) ? fmi2True : fmi2False;
        break;
    case VR_COUNT: value->integer = d->count; break;
    case VR_POSITIVE: value->boolean = y_real(d) > 0.0 ? fmi2True : fmi2False; break;
    case VR_GAIN: value->real = d->gain; break;
    case VR_OFFSET_INT: value->integer = d->offset_int; break;
    case VR_INVERT: value->boolean = d->invert; break;
    case VR_LABEL: value->string = d->label; break;
    }
    return fmi2OK;
}

static fmi2Status set(Instance *inst, fmi2ValueReference vr, Value value)
{
    Data *d = (Data *)inst->data;

    switch (vr) {
    case VR_U_REAL: d->u_real = value.real; break;
    case VR_U_INT: d->u_int = value.integer; break;
    case VR_U_BOOL: d->u_bool = value.boolean; break;
    case VR_GAIN: d->gain = value.real; break;
    case VR_OFFSET_INT: d->offset_int = value.integer; break;
    case VR_INVERT: d->invert = value.boolean; break;
    case VR_LABEL: return copy_string(inst, &d->label, value.string);
    }
    return fmi2OK;
}

static fmi2Status do_step(Instance *inst, fmi2Real t, fmi2Real h)
{
    Data *d = (Data *)inst->data;

    if (d->count == INT_MAX) {
        return fail(inst, "fmi2DoStep refused: output count = %d cannot count another step "
                    "(fmi2Integer range)", (int)d->count);
    }
    d->count++;
    inst->time = t + h;
    return fmi2OK;
}

static void release(Instance *inst)
{
    free_string(inst, &((Data *)inst->data)->label);
}

const Model MODEL = {
    .identifier = "TypesC", .guid = "{3f8e2b71-9c4d-4a05-b6e2-7d1a0c5f9e48}",
    .variables = VARIABLES, .n_variables = N_VARIABLES, .data_size = sizeof(Data),
    .set_start_values = set_start_values, .get = get, .set = set, .do_step = do_step,
    .release = release,
};
