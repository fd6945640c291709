/*
 * A plain C FMI 2.0 co-simulation host (tests only): a process without Python that loads a
 * native FMU's binary, instantiates it, sets start values, initialises, steps it and prints
 * the outputs as text, one line per communication point: "t v1 v2 ..." (%.17g, so every
 * double reads back exactly).
 *
 *   host LIBRARY GUID STEP N_STEPS OUTPUT_VRS [r:VR=VALUE | i:VR=VALUE | b:VR=VALUE]...
 *
 * OUTPUT_VRS is a comma-separated list of Real value references; the start values are set
 * after fmi2EnterInitializationMode. Log messages go to stderr. Exit code 0, or 1 when a call
 * fails (the failing call is named on stderr). Builds on Linux (dlopen) and with mingw-w64
 * (LoadLibrary), so the same host runs the win64 binary under wine.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
#define LOAD(path) ((void *)LoadLibraryA(path))
#define SYMBOL(lib, name) ((void *)GetProcAddress((HMODULE)(lib), name))
#else
#include <dlfcn.h>
#define LOAD(path) dlopen(path, RTLD_NOW | RTLD_LOCAL)
#define SYMBOL(lib, name) dlsym(lib, name)
#endif

#include "fmi2Functions.h"

#define MAX_OUTPUTS 64

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%d] %s %s: ", (int)status, instance, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void *need(void *lib, const char *name)
{
    void *f = SYMBOL(lib, name);
    if (f == NULL) {
        fprintf(stderr, "host: %s not found in the library\n", name);
        exit(1);
    }
    return f;
}

#define CHECK(call, what) do { if ((call) > fmi2Warning) { \
    fprintf(stderr, "host: %s failed\n", what); return 1; } } while (0)

int main(int argc, char **argv)
{
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference outputs[MAX_OUTPUTS];
    fmi2Real values[MAX_OUTPUTS];
    size_t n_outputs = 0;
    double step, t = 0.0;
    long n_steps, k;
    int i;
    char *list, *item;
    void *lib;
    fmi2Component c;

    if (argc < 6) {
        fprintf(stderr, "usage: host LIBRARY GUID STEP N_STEPS OUTPUT_VRS [r|i|b:VR=VALUE]...\n");
        return 2;
    }
    lib = LOAD(argv[1]);
    if (lib == NULL) {
        fprintf(stderr, "host: cannot load %s\n", argv[1]);
        return 1;
    }
    step = strtod(argv[3], NULL);
    n_steps = strtol(argv[4], NULL, 10);
    list = argv[5];
    for (item = strtok(list, ","); item != NULL && n_outputs < MAX_OUTPUTS; item = strtok(NULL, ",")) {
        outputs[n_outputs++] = (fmi2ValueReference)strtoul(item, NULL, 10);
    }

    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)need(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)need(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)need(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_init = (fmi2ExitInitializationModeTYPE *)need(lib, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE *set_real = (fmi2SetRealTYPE *)need(lib, "fmi2SetReal");
    fmi2SetIntegerTYPE *set_integer = (fmi2SetIntegerTYPE *)need(lib, "fmi2SetInteger");
    fmi2SetBooleanTYPE *set_boolean = (fmi2SetBooleanTYPE *)need(lib, "fmi2SetBoolean");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)need(lib, "fmi2GetReal");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)need(lib, "fmi2DoStep");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)need(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)need(lib, "fmi2FreeInstance");

    c = instantiate("host", fmi2CoSimulation, argv[2], "", &callbacks, fmi2False, fmi2False);
    if (c == NULL) {
        fprintf(stderr, "host: fmi2Instantiate failed\n");
        return 1;
    }
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    CHECK(enter(c), "fmi2EnterInitializationMode");
    for (i = 6; i < argc; i++) {
        char kind = argv[i][0];
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i] + 2, &item, 10);
        const char *text = item + 1;
        if (kind == 'r') {
            fmi2Real value = strtod(text, NULL);
            CHECK(set_real(c, &vr, 1, &value), argv[i]);
        } else if (kind == 'i') {
            fmi2Integer value = (fmi2Integer)strtol(text, NULL, 10);
            CHECK(set_integer(c, &vr, 1, &value), argv[i]);
        } else {
            fmi2Boolean value = strcmp(text, "true") == 0 || strcmp(text, "1") == 0;
            CHECK(set_boolean(c, &vr, 1, &value), argv[i]);
        }
    }
    CHECK(exit_init(c), "fmi2ExitInitializationMode");
    for (k = 0; k <= n_steps; k++) {
        size_t j;
        if (k > 0) {
            CHECK(do_step(c, t, step, fmi2True), "fmi2DoStep");
            t = (double)k * step;
        }
        CHECK(get_real(c, outputs, n_outputs, values), "fmi2GetReal");
        printf("%.17g", t);
        for (j = 0; j < n_outputs; j++) {
            printf(" %.17g", values[j]);
        }
        printf("\n");
    }
    CHECK(terminate(c), "fmi2Terminate");
    free_instance(c);
    return 0;
}
