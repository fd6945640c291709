/*
 * FirstOrderLagC: a small FMI 2.0 co-simulation FMU written in plain C, on the tests' shared
 * fmi2 frame (tests/c_frame/frame.h: life cycle, checks, error messages).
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
 *     1  y   Real output,          y0 until fmi2ExitInitializationMode, [N.m]; no direct
 *                                  feedthrough
 *     2  T   Real parameter fixed, start 0.02, [s], must be finite and > 0
 *     3  y0  Real parameter fixed, start 0,    [N.m], must be finite
 */
#include <math.h>

#include "frame.h"

enum { VR_U, VR_Y, VR_T, VR_Y0, N_VARIABLES };

static const Variable VARIABLES[N_VARIABLES] = {
    {"u", TYPE_REAL, CAUSALITY_INPUT, "N.m"},
    {"y", TYPE_REAL, CAUSALITY_OUTPUT, "N.m"},
    {"T", TYPE_REAL, CAUSALITY_PARAMETER, "s"},
    {"y0", TYPE_REAL, CAUSALITY_PARAMETER, "N.m"},
};

typedef struct {
    fmi2Real u, y, T, y0;
} Data;

static fmi2Status set_start_values(Instance *inst)
{
    Data *d = (Data *)inst->data;

    d->u = 0.0;
    d->T = 0.02;
    d->y0 = 0.0;
    d->y = d->y0;
    return fmi2OK;
}

static fmi2Status get(Instance *inst, fmi2ValueReference vr, Value *value)
{
    const Data *d = (const Data *)inst->data;

    switch (vr) {
    case VR_U: value->real = d->u; break;
    case VR_Y:
        /* before fmi2ExitInitializationMode, y is what it will start from */
        value->real = (inst->state & (STATE_INSTANTIATED | STATE_INITIALIZATION_MODE))
                      ? d->y0 : d->y;
        break;
    case VR_T: value->real = d->T; break;
    case VR_Y0: value->real = d->y0; break;
    }
    return fmi2OK;
}

static fmi2Status set(Instance *inst, fmi2ValueReference vr, Value value)
{
    Data *d = (Data *)inst->data;
    char text[32];

    switch (vr) {
    case VR_U: d->u = value.real; break;
    case VR_T:
        if (!(value.real > 0.0)) {
            format_real(text, sizeof text, value.real);
            return fail(inst, "fmi2SetReal refused: parameter T = %s, expected a time constant "
                        "> 0 [s]", text);
        }
        d->T = value.real;
        break;
    case VR_Y0: d->y0 = value.real; break;
    }
    return fmi2OK;
}

static void exit_initialization(Instance *inst)
{
    Data *d = (Data *)inst->data;

    d->y = d->y0;
}

static fmi2Status do_step(Instance *inst, fmi2Real t, fmi2Real h)
{
    Data *d = (Data *)inst->data;

    /* exact for u held constant over [t, t + h] */
    d->y = d->u + (d->y - d->u) * exp(-h / d->T);
    inst->time = t + h;
    return fmi2OK;
}

const Model MODEL = {
    .identifier = "FirstOrderLagC", .guid = "{5a1d3c2e-7f40-4b8e-9c61-0e2f4a7b9d13}",
    .variables = VARIABLES, .n_variables = N_VARIABLES, .data_size = sizeof(Data),
    .set_start_values = set_start_values, .get = get, .set = set,
    .exit_initialization = exit_initialization, .do_step = do_step,
};
