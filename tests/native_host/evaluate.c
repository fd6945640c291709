/*
 * Test access to a native FMU's generated equations (tests/test_native_equations.py): this
 * file includes the generated model file and exports its functions on plain arrays, so the
 * test can call the generated C right-hand side, outputs and updates through ctypes and
 * compare them with the Python model functions.
 */
#include <string.h>

#include "model.c"

static int domain_error;

static UamsInstance view(double *v, double *d)
{
    UamsInstance inst;
    memset(&inst, 0, sizeof inst);
    inst.domain_error = &domain_error;
    inst.v = v;
    inst.d = d;
    if (UAMS_MODEL.derive != NULL) {
        UAMS_MODEL.derive(&inst);
    }
    return inst;
}

void test_rhs(double *v, double *d, const double *x, double *dx)
{
    UamsInstance inst = view(v, d);
    UAMS_MODEL.rhs(&inst, x, dx);
}

double test_energy(double *v, double *d, const double *x)
{
    UamsInstance inst = view(v, d);
    return UAMS_MODEL.energy(&inst, x);
}

void test_compute(double *v, double *d, double t, double *out)
{
    UamsInstance inst = view(v, d);
    UAMS_MODEL.compute(&inst, t, out);
}

void test_update(double *v, double *d, double h, const double *x, double *next)
{
    UamsInstance inst = view(v, d);
    UAMS_MODEL.update(&inst, h, x, next);
}

/* controllers: A(x), B(x) of the configuration in v (the plant's, row-major) */
void test_factorize(double *v, double *d, const double *x, double *a, double *b)
{
    UamsInstance inst = view(v, d);
    UAMS_MODEL.controller->factorize(&inst, x, a, b);
}

/* the sliding mode (SmcPendubot): the regular form x_r of the inputs in v, the first block's
   reference, b(x2), Q(x) at (chi, x2) = at, the admissible region's refusal (1 and its text) */
void test_regular_state(double *v, double *d, double *x)
{
    UamsInstance inst = view(v, d);
    UAMS_MODEL.controller->state(&inst, x);
}

void test_first_block_reference(double *v, double *d, double *ref)
{
    UamsInstance inst = view(v, d);
    UAMS_MODEL.controller->reference(&inst, ref);
}

double test_input_gain(double *v, double *d)
{
    UamsInstance inst = view(v, d);
    return UAMS_MODEL.controller->sliding->input_gain(&inst);
}

void test_state_weights(double *v, double *d, const double *at, double *q)
{
    UamsInstance inst = view(v, d);
    UAMS_MODEL.controller->sliding->state_weights(&inst, at, q);
}

int test_inadmissible(double *v, double *d, char *message, size_t size)
{
    UamsInstance inst = view(v, d);
    return UAMS_MODEL.controller->sliding->inadmissible(&inst, message, size);
}

/* the sliding mode's super-twisting term nu and the integral term after a step h, at
   x = (sigma, w), with k1, k2 in v */
double test_super_twisting(double *v, double *d, const double *x)
{
    UamsInstance inst = view(v, d);
    return UAMS_MODEL.controller->sliding->super_twisting(&inst, x);
}

double test_super_twisting_integral(double *v, double *d, double h, const double *x)
{
    UamsInstance inst = view(v, d);
    return UAMS_MODEL.controller->sliding->super_twisting_integral(&inst, h, x);
}
