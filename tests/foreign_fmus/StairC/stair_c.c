/*
 * StairC: a counter that ends the simulation, like the Reference-FMUs' Stair (see
 * tests/c_frame/frame.h).
 *
 *     counter = 1 + floor(t - t_start)    (1 at the start, +1 at every whole second after it)
 *
 * where t is the time reached. The step that reaches stop_at (within TIME_TOLERANCE) ends the
 * simulation: the time reached is stop_at (or the step's start if it was already past it),
 * fmi2DoStep returns fmi2Discard, fmi2GetBooleanStatus(fmi2Terminated) gives fmi2True and
 * fmi2GetRealStatus(fmi2LastSuccessfulTime) the time reached; counter is valid at that time.
 * Steps are whole-second multiples only up to rounding: TIME_TOLERANCE absorbs the rounding of
 * summed communication steps (ten steps of 0.1 s reach t_start + 1 s).
 */
#include <limits.h>
#include <math.h>

#include "frame.h"

#define TIME_TOLERANCE 1e-9 /* [s] */

enum { VR_COUNTER, VR_STOP_AT, N_VARIABLES };

static const Variable VARIABLES[N_VARIABLES] = {
    {"counter", TYPE_INTEGER, CAUSALITY_OUTPUT, NULL},
    {"stop_at", TYPE_REAL, CAUSALITY_PARAMETER, "s"},
};

typedef struct {
    fmi2Real stop_at; /* [s] */
} Data;

static fmi2Status set_start_values(Instance *inst)
{
    ((Data *)inst->data)->stop_at = 8.8;
    return fmi2OK;
}

static fmi2Status get(Instance *inst, fmi2ValueReference vr, Value *value)
{
    const double elapsed = floor(inst->time - inst->start_time + TIME_TOLERANCE);
    char t_text[32];

    switch (vr) {
    case VR_COUNTER:
        if (!(elapsed <= (double)INT_MAX - 1.0)) {
            format_real(t_text, sizeof t_text, inst->time);
            return fail(inst, "output counter at t = %s s is outside the fmi2Integer range",
                        t_text);
        }
        value->integer = 1 + (fmi2Integer)elapsed;
        break;
    case VR_STOP_AT: value->real = ((const Data *)inst->data)->stop_at; break;
    }
    return fmi2OK;
}

static fmi2Status set(Instance *inst, fmi2ValueReference vr, Value value)
{
    if (vr == VR_STOP_AT) {
        ((Data *)inst->data)->stop_at = value.real;
    }
    return fmi2OK;
}

static fmi2Status do_step(Instance *inst, fmi2Real t, fmi2Real h)
{
    const fmi2Real stop_at = ((const Data *)inst->data)->stop_at;
    char t_text[32], reached_text[32];

    if (t + h < stop_at - TIME_TOLERANCE) {
        inst->time = t + h;
        return fmi2OK;
    }
    inst->time = t < stop_at ? stop_at : t;
    inst->terminated = fmi2True;
    format_real(t_text, sizeof t_text, t + h);
    format_real(reached_text, sizeof reached_text, inst->time);
    report(inst, fmi2Discard, "logStatusDiscard", "fmi2DoStep to t = %s s stopped at t = %s s: "
           "stop_at reached, the simulation ends (fmi2Terminated)", t_text, reached_text);
    return fmi2Discard;
}

const Model MODEL = {
    .identifier = "StairC", .guid = "{b4d07c35-62e1-4f9a-a8c3-15e9f27d40b6}",
    .variables = VARIABLES, .n_variables = N_VARIABLES, .data_size = sizeof(Data),
    .set_start_values = set_start_values, .get = get, .set = set, .do_step = do_step,
};
