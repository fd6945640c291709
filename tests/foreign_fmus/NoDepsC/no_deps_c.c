/*
 * NoDepsC: y = k * u + b, direct feedthrough, whose modelDescription.xml declares no output
 * dependencies (see tests/c_frame/frame.h). y is computed from the current u whenever it is read.
 */
#include "frame.h"

enum { VR_U, VR_Y, VR_K, VR_B, N_VARIABLES };

static const Variable VARIABLES[N_VARIABLES] = {
    {"u", TYPE_REAL, CAUSALITY_INPUT, "V"},
    {"y", TYPE_REAL, CAUSALITY_OUTPUT, "V"},
    {"k", TYPE_REAL, CAUSALITY_PARAMETER, NULL},
    {"b", TYPE_REAL, CAUSALITY_PARAMETER, "V"},
};

typedef struct {
    fmi2Real u, k, b;
} Data;

static fmi2Status set_start_values(Instance *inst)
{
    Data *d = (Data *)inst->data;

    d->u = 0.0;
    d->k = 0.5;
    d->b = 1.0;
    return fmi2OK;
}

static fmi2Status get(Instance *inst, fmi2ValueReference vr, Value *value)
{
    const Data *d = (const Data *)inst->data;

    switch (vr) {
    case VR_U: value->real = d->u; break;
    case VR_Y: value->real = d->k * d->u + d->b; break;
    case VR_K: value->real = d->k; break;
    case VR_B: value->real = d->b; break;
    }
    return fmi2OK;
}

static fmi2Status set(Instance *inst, fmi2ValueReference vr, Value value)
{
    Data *d = (Data *)inst->data;

    switch (vr) {
    case VR_U: d->u = value.real; break;
    case VR_K: d->k = value.real; break;
    case VR_B: d->b = value.real; break;
    }
    return fmi2OK;
}

static fmi2Status do_step(Instance *inst, fmi2Real t, fmi2Real h)
{
    inst->time = t + h;
    return fmi2OK;
}

const Model MODEL = {
    .identifier = "NoDepsC", .guid = "{71c9e0a4-d35b-4e86-9f12-a6b83c0d5e27}",
    .variables = VARIABLES, .n_variables = N_VARIABLES, .data_size = sizeof(Data),
    .set_start_values = set_start_values, .get = get, .set = set, .do_step = do_step,
};
