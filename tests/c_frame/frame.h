/*
 * The FMI 2.0 co-simulation frame of the tests' plain C FMUs (tests/c_fmu: FirstOrderLagC;
 * tests/foreign_fmus: TypesC, StairC, NoDepsC).
 *
 * frame.c implements every fmi2 function once: the life cycle, the state machine, logging,
 * the checks of fmi2Set and fmi2Get calls (value reference, type, causality, state, finite
 * Reals, Booleans that are fmi2True or fmi2False, non-null Strings) and the status inquiry.
 * A model (one C file per FMU) only describes its variables and supplies the hooks of the
 * Model structure below; it keeps its values in its own data, reached as inst->data, so that
 * several instances in one process are independent (nothing is global but constant tables).
 *
 * Value references are the indices of the model's variable table; every parameter is fixed
 * (settable before fmi2ExitInitializationMode only), every input settable until fmi2Terminate.
 */
#ifndef C_FRAME_H
#define C_FRAME_H

#include <stddef.h>

#include "fmi2Functions.h"

typedef enum { TYPE_REAL, TYPE_INTEGER, TYPE_BOOLEAN, TYPE_STRING } VariableType;
typedef enum { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT } Causality;

typedef struct {
    const char *name;
    VariableType type;
    Causality causality;
    const char *unit; /* as in modelDescription.xml, for messages; NULL if it has none */
} Variable;

typedef union {
    fmi2Real real;
    fmi2Integer integer;
    fmi2Boolean boolean;
    fmi2String string;
} Value;

/* Life cycle of an instance (FMI 2.0 CS state machine, without the asynchronous states). */
typedef enum {
    STATE_INSTANTIATED = 1 << 0,
    STATE_INITIALIZATION_MODE = 1 << 1,
    STATE_STEP_COMPLETE = 1 << 2,
    STATE_STEP_FAILED = 1 << 3, /* fmi2DoStep returned fmi2Discard */
    STATE_TERMINATED = 1 << 4
} State;

#define MESSAGE_SIZE 512

typedef struct {
    fmi2CallbackFunctions callbacks; /* copied: the importer's struct need not outlive the call */
    char *name;                      /* the instance name */
    State state;
    fmi2Boolean logging_on;
    int failed;                      /* an fmi2Error was returned: refused until fmi2Reset */
    char failure[MESSAGE_SIZE];      /* the first error message */
    fmi2Real start_time;             /* from fmi2SetupExperiment [s] */
    fmi2Real time;                   /* time reached, fmi2LastSuccessfulTime [s] */
    fmi2Boolean terminated;          /* the model ended the simulation (fmi2Terminated) */
    void *data;                      /* the model's values, model.data_size bytes, zeroed */
} Instance;

typedef struct {
    const char *identifier; /* modelIdentifier, also the prefix of every log message */
    const char *guid;
    const Variable *variables; /* indexed by value reference */
    size_t n_variables;
    size_t data_size;
    /* Store the start values (called at fmi2Instantiate and fmi2Reset). Returns fmi2Error
       (after fail()) if memory for a string cannot be allocated. */
    fmi2Status (*set_start_values)(Instance *inst);
    /* Read variable vr (type already checked); fmi2Error (after fail()) if its value cannot
       be represented. */
    fmi2Status (*get)(Instance *inst, fmi2ValueReference vr, Value *value);
    /* Store variable vr (type, causality, state and the generic checks already passed);
       fmi2Error (after fail()) to refuse it. */
    fmi2Status (*set)(Instance *inst, fmi2ValueReference vr, Value value);
    /* Compute the values that the start values and parameters determine, when
       fmi2ExitInitializationMode enters step mode (NULL if there are none). */
    void (*exit_initialization)(Instance *inst);
    /* Advance from t by h (h >= 0, both finite): set inst->time to the time reached and
       return fmi2OK, or set inst->terminated and return fmi2Discard to end the simulation. */
    fmi2Status (*do_step)(Instance *inst, fmi2Real t, fmi2Real h);
    /* Free what the model allocated in its data (NULL if it allocates nothing). */
    void (*release)(Instance *inst);
} Model;

extern const Model MODEL; /* defined by the model's C file */

/* Log "<identifier> '<instance>': <message>" at fmi2Error status (always), remember the first
   failure (the instance is refused until fmi2Reset) and return fmi2Error. */
fmi2Status fail(Instance *inst, const char *format, ...);

/* Log a message at the given status and category (always, not only with debug logging). */
void report(const Instance *inst, fmi2Status status, const char *category,
            const char *format, ...);

/* Replace *slot (NULL or from copy_string) by a copy of text made with the importer's
   allocator; fmi2Error (after fail()) if out of memory, *slot unchanged. */
fmi2Status copy_string(Instance *inst, char **slot, const char *text);

/* Free a string from copy_string and set *slot to NULL. */
void free_string(Instance *inst, char **slot);

/* Format a real so that it reads back to the same double, as briefly as possible. */
void format_real(char *buffer, size_t size, double value);

#endif
