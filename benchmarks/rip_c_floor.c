/* The floor of the co-simulation loop benchmark (benchmarks/c_floor.py builds and runs it):
 * a plain C program stepping FMUs whose generated model files (builders/native) and C runtime
 * are linked into it statically, each under its own fmi2 function prefix, with the master's
 * Jacobi loop written out: no Python, no dynamic loading, no schedule, no checks beyond the
 * FMI statuses. What the scenario is (instances, start values, connections, recorded
 * variables) comes from the generated floor_config.h.
 *
 * Usage: rip_c_floor ROWS_FILE   (writes the recorded rows as doubles, prints the loop's
 * wall time in seconds: initialisation and stepping, not the process start)
 */
#define _POSIX_C_SOURCE 199309L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

typedef struct {
    const char *name, *guid;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization;
    fmi2ExitInitializationModeTYPE *exit_initialization;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
    size_t n_starts;
    const fmi2ValueReference *start_vrs;
    const fmi2Real *start_values;
    size_t n_inputs;
    const fmi2ValueReference *input_vrs;
    const size_t *input_sources;    /* index in the output values of all instances */
    size_t n_outputs;
    const fmi2ValueReference *output_vrs;
    size_t output_offset;           /* where this instance's outputs start in them */
    size_t n_recorded;
    const fmi2ValueReference *recorded_vrs;
} Slave;

#include "floor_config.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "%s [%s, status %d]: ", instance, category, (int)status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void check(fmi2Status status, const Slave *s, const char *call, double t)
{
    if (status > fmi2Warning) {
        fprintf(stderr, "instance %s: %s returned %d at t = %.9g s\n", s->name, call, (int)status, t);
        exit(1);
    }
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static fmi2Component components[N_SLAVES];
static fmi2Real outputs[N_OUTPUTS + 1];
static fmi2Real inputs[N_SLAVES][MAX_INPUTS + 1];

static void set_inputs(int i, double t)
{
    const Slave *s = &SLAVES[i];
    for (size_t j = 0; j < s->n_inputs; j++)
        inputs[i][j] = outputs[s->input_sources[j]];
    if (s->n_inputs)
        check(s->set_real(components[i], s->input_vrs, s->n_inputs, inputs[i]), s, "fmi2SetReal", t);
}

static void get_outputs(int i, double t)
{
    const Slave *s = &SLAVES[i];
    if (s->n_outputs)
        check(s->get_real(components[i], s->output_vrs, s->n_outputs, outputs + s->output_offset),
              s, "fmi2GetReal", t);
}

static void sample(double t, double *row)
{
    *row++ = t;
    for (int i = 0; i < N_SLAVES; i++) {
        const Slave *s = &SLAVES[i];
        if (s->n_recorded) {
            check(s->get_real(components[i], s->recorded_vrs, s->n_recorded, row), s, "fmi2GetReal", t);
            row += s->n_recorded;
        }
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s ROWS_FILE\n", argv[0]);
        return 2;
    }
    size_t n_rows = 1 + N_STEPS / RECORD_EVERY;
    double *rows = calloc(n_rows * N_COLUMNS, sizeof(double));
    if (rows == NULL)
        return 1;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    double started = now();
    for (int i = 0; i < N_SLAVES; i++) {
        const Slave *s = &SLAVES[i];
        components[i] = s->instantiate(s->name, fmi2CoSimulation, s->guid, "file:///tmp",
                                       &callbacks, fmi2False, fmi2False);
        if (components[i] == NULL) {
            fprintf(stderr, "instance %s: fmi2Instantiate failed\n", s->name);
            return 1;
        }
        check(s->setup_experiment(components[i], fmi2False, 0.0, T0, fmi2True, T0 + N_STEPS * STEP),
              s, "fmi2SetupExperiment", T0);
        if (s->n_starts)
            check(s->set_real(components[i], s->start_vrs, s->n_starts, s->start_values), s,
                  "fmi2SetReal (start values)", T0);
        check(s->enter_initialization(components[i]), s, "fmi2EnterInitializationMode", T0);
    }
    for (int i = 0; i < N_SLAVES; i++) {
        set_inputs(i, T0);
        get_outputs(i, T0);
    }
    for (int i = 0; i < N_SLAVES; i++)
        check(SLAVES[i].exit_initialization(components[i]), &SLAVES[i], "fmi2ExitInitializationMode", T0);
    for (int i = 0; i < N_SLAVES; i++) {
        set_inputs(i, T0);
        get_outputs(i, T0);
    }
    sample(T0, rows);
    size_t row = 1;
    for (long long k = 0; k < N_STEPS; k++) {
        double t = T0 + (double)k * STEP;
        for (int i = 0; i < N_SLAVES; i++)
            set_inputs(i, t);
        for (int i = 0; i < N_SLAVES; i++)
            check(SLAVES[i].do_step(components[i], t, STEP, fmi2True), &SLAVES[i], "fmi2DoStep", t);
        for (int i = 0; i < N_SLAVES; i++)
            get_outputs(i, t + STEP);
        if ((k + 1) % RECORD_EVERY == 0)
            sample(T0 + (double)(k + 1) * STEP, rows + N_COLUMNS * row++);
    }
    for (int i = 0; i < N_SLAVES; i++) {
        SLAVES[i].terminate(components[i]);
        SLAVES[i].free_instance(components[i]);
    }
    double wall = now() - started;
    FILE *out = fopen(argv[1], "wb");
    if (out == NULL || fwrite(rows, sizeof(double), row * N_COLUMNS, out) != row * N_COLUMNS) {
        fprintf(stderr, "cannot write %s\n", argv[1]);
        return 1;
    }
    fclose(out);
    free(rows);
    printf("%.9f\n", wall);
    return 0;
}
