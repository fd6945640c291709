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
